# %% [markdown]
# # A 6U on a sun-synchronous orbit, from Python
#
# A notebook-style script (cells marked `# %%`, as Jupyter, VS Code and jupytext read them):
# load a case, change its gain, simulate, read the answers and the series, compare two gains.
# `tests/test_api.py` runs it; run it yourself with `python examples/notebook_6u.py`.

# %%
from pathlib import Path

import magstab

HERE = Path(__file__).resolve().parent
case = magstab.load(HERE / "cubesat-6u-sso.toml")
cfg = case.config
print(case.name, "- i =", cfg.orbit.inclination_deg, "deg, period", round(cfg.orbit.period_s / 60, 2), "min")

# %% [markdown]
# ## Simulate the case as it is (10 orbits), then at twice the gain
# `with_values` takes any case-file key and checks it exactly as a case file is checked.

# %%
runs = {}
for gain in (2e4, 4e4):
    runs[gain] = magstab.simulate(case.with_values({"control.gain": gain}), orbits=10)

for gain, run in runs.items():
    det = run.answers["detumble"]
    rate = run.answers["final_orbit_rate_deg_s"]
    print(f"k = {gain:.3g} A m^2 s/T: detumbled (|w| < {det['threshold_deg_s']:g} deg/s) after "
          f"{det['hours']:.3g} h; last-orbit rate {rate['mean']:.3g} deg/s = {rate['mean_omega0']:.3g} omega0")

# %% [markdown]
# ## The series as a pandas DataFrame, the predictions as a table

# %%
df = runs[4e4].series_frame()
print(df[["t_orbits", "spin_rate_orbital", "spin_axis_to_orbit_normal_deg"]].tail(3))
late = df[df["t_orbits"] > 5]
print("mean spin-axis tilt from the orbit normal after 5 orbits:", round(float(late["spin_axis_to_orbit_normal_deg"].mean()), 3), "deg")

verdicts = runs[4e4].verdicts_frame()
print(verdicts[["name", "verdict", "prediction", "simulation"]].to_string(index=False))
