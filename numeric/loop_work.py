r"""Loop work of a rod model under a prescribed axial field: the driver, and the docs' comparison table.

:func:`drive` integrates any :class:`~magstab.numeric.hysteresis.HysteresisModel` along a
field history ``H(t)`` with its exact rate, exactly as the attitude integrators do: fixed-step
RK4 on the model's memory with the field and its rate at each stage (so the limiting loop picks
its branch from the stage's own ``dH/dt``), then the memory bookkeeping once per accepted step.
The work the field does on the material is ``W = mu0 int H dM`` [J/m^3] (``oint H dB`` over a
closed cycle; :mod:`magstab.numeric.hysteresis`), taken by the trapezoidal rule on the step
grid, at the step ends *and* through each jump of ``M`` between the last stage and the step end.

:func:`loop_work_table` and :func:`loop_work_markdown` produce the table of loop work per cycle
against amplitude for every model on one material that docs/passive.md carries (a test checks
that the committed table is current).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from magstab.numeric.hysteresis import HysteresisModel, Material, material
from magstab.symbolic.constants import MU0

__all__ = ["sine_cycle_work", "drive", "cycle_work", "LoopWorkRow", "loop_work_table", "loop_work_markdown", "TABLE_AMPLITUDES_A_M"]

#: Field amplitudes [A/m] of the docs' material table.
TABLE_AMPLITUDES_A_M: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 32.0)

#: External field amplitudes [A/m] of the docs' rod table (orbit fields along a rod are tens of A/m).
ROD_AMPLITUDES_A_M: tuple[float, ...] = (5.0, 10.0, 20.0, 26.0, 32.0)

#: The rod of the docs' rod table: length, diameter [m] (a common CubeSat damper rod).
TABLE_ROD_M: tuple[float, float] = (0.1, 0.001)


@functools.lru_cache(maxsize=64)
def _run(model: HysteresisModel, N: float, n_steps: int) -> ca.Function:
    """The stepper rolled over ``n_steps`` steps (cached: property tests drive one model many times)."""
    return _stepper(model, N).mapaccum("run", n_steps)


def _stepper(model: HysteresisModel, N: float) -> ca.Function:
    """One RK4 step of the memory under a prescribed field, then ``post_step``.

    ``(mem, H[3], Hdot[3], h) -> (mem_after, M_end)`` with ``H``/``Hdot`` at ``t, t + h/2, t + h``;
    ``M_end`` uses the end's exact rate (:meth:`~HysteresisModel.magnetisation_at`).
    """
    n = model.n_mem
    m, H, Hd, h = ca.SX.sym("m", n), ca.SX.sym("H", 3), ca.SX.sym("Hd", 3), ca.SX.sym("h")
    k1 = model.mem_rhs(H[0], Hd[0], m, N)
    k2 = model.mem_rhs(H[1], Hd[1], m + h / 2 * k1, N)
    k3 = model.mem_rhs(H[1], Hd[1], m + h / 2 * k2, N)
    k4 = model.mem_rhs(H[2], Hd[2], m + h * k3, N)
    m_fix = model.post_step(m, m + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), H[0], H[2], N)
    return ca.Function("step", [m, H, Hd, h], [m_fix, model.magnetisation_at(H[2], Hd[2], m_fix, N)])


def drive(
    model: HysteresisModel,
    H_of_t: Callable[[np.ndarray], np.ndarray],
    Hdot_of_t: Callable[[np.ndarray], np.ndarray],
    t_end: float,
    n_steps: int,
    N: float = 0.0,
    mem0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate ``model`` along ``H(t)`` (vectorised callables) with ``n_steps`` fixed steps.

    Returns
    -------
    t, H, M : ndarray
        On the ``n_steps + 1`` grid points; ``M`` [A/m] at each point on the branch of the rate
        just before it (the end of the step that reaches it; the start's rate at ``t = 0``).
    """
    t = np.linspace(0.0, t_end, n_steps + 1)
    h = t[1] - t[0]
    Hg, Hm = np.asarray(H_of_t(t), float), np.asarray(H_of_t(t[:-1] + h / 2), float)
    # a stage's rate is the rate inside its step: at a corner of the history (a turning point on a
    # grid point) the step before sees the rate before it, the step after the rate after it
    eps = 1e-9 * h
    D0, Dm, D1 = (np.asarray(Hdot_of_t(x), float) * np.ones(n_steps) for x in (t[:-1] + eps, t[:-1] + h / 2, t[1:] - eps))
    Hin = np.vstack([Hg[:-1], Hm, Hg[1:]])
    Din = np.vstack([D0, Dm, D1])
    run = _run(model, float(N), int(n_steps))
    m0 = model.mem0(float(Hg[0]), N) if mem0 is None else np.asarray(mem0, float)
    _, M = run(m0, Hin, Din, h)
    M0 = float(ca.Function("M0", [], [model.magnetisation_at(Hg[0], D0[0], ca.DM(m0), N)])()["o0"])
    return t, Hg, np.concatenate([[M0], np.array(M).ravel()])


def cycle_work(H: np.ndarray, M: np.ndarray) -> float:
    """``mu0 int H dM`` [J/m^3] by the trapezoidal rule along a sampled history."""
    return float(MU0 * np.sum(0.5 * (H[1:] + H[:-1]) * np.diff(M)))


def sine_cycle_work(model: HysteresisModel, H_amp: float, N: float = 0.0, cycles: int = 4, n_per: int = 2000) -> float:
    """Work [J/m^3] of the last of ``cycles`` sine cycles of amplitude ``H_amp`` (the first settle).

    Parameters
    ----------
    model : HysteresisModel
        The rod material's model.
    H_amp : float
        Amplitude of the external field along the rod [A/m].
    N : float
        Demagnetising factor (0: the material's own loop).
    cycles : int
        Sine cycles driven; the last one's work is returned.
    n_per : int
        Samples per cycle.

    Returns
    -------
    float
        ``oint H dB`` of the last cycle [J/m^3].
    """
    w = 2.0 * math.pi
    t, H, M = drive(model, lambda t: H_amp * np.sin(w * t), lambda t: H_amp * w * np.cos(w * t),
                    float(cycles), cycles * n_per, N=N)
    last = slice((cycles - 1) * n_per, None)
    return cycle_work(H[last], M[last])


@dataclass(frozen=True)
class LoopWorkRow:
    """One amplitude of the table: each model's work per cycle [J/m^3] and the Rayleigh cube."""

    H_amp_A_m: float
    work_J_m3: dict[str, float]
    cube_J_m3: float


def table_models(mat: Material | str = "HyMu-80") -> dict[str, HysteresisModel]:
    """Every model built from one datasheet (``Hc``, ``Br``, ``Bs``, ``mu_r_in``).

    ``rayleigh`` takes ``alpha_R`` from the play fit to the same datasheet (the uniform-friction
    rod whose small loops are Rayleigh's; :func:`magstab.numeric.hysteresis_play.fit_remanence`),
    so that the cube column is that law, not a number chosen for the table.  Jiles-Atherton is
    absent: a datasheet gives none of its five constants.
    """
    from magstab.numeric.hysteresis import FlatleyHenretty, Parallelogram, Rayleigh
    from magstab.numeric.hysteresis_limiting import LimitingLoop
    from magstab.numeric.hysteresis_play import PlayRod

    mat = material(mat) if isinstance(mat, str) else mat
    play = PlayRod.from_material(mat)
    return {
        "limiting-loop": LimitingLoop.from_material(mat),
        "flatley-henretty": FlatleyHenretty.from_material(mat),
        "play": play,
        "rayleigh": Rayleigh(mu_in=mat.mu_r_in, alpha_R=play.fit.alpha_R),
        "parallelogram": Parallelogram.from_material(mat),
    }


def loop_work_table(mat: Material | str = "HyMu-80", amplitudes=TABLE_AMPLITUDES_A_M, N: float = 0.0) -> list[LoopWorkRow]:
    """Work per cycle [J/m^3] of every :func:`table_models` model at each external amplitude.

    ``N`` is the rod's demagnetising factor (0: the material's own loop).  ``cube_J_m3`` is
    Rayleigh's small-amplitude law ``mu0 4/3 alpha_R h^3`` with the table's ``alpha_R`` and the
    internal amplitude ``h`` of the Rayleigh rod: the yardstick for how small loops scale.
    """
    models = table_models(mat)
    ray = models["rayleigh"]
    return [
        LoopWorkRow(
            H_amp_A_m=float(a),
            work_J_m3={k: sine_cycle_work(m, float(a), N) for k, m in models.items()},
            cube_J_m3=MU0 * ray.loop_area_external(float(a), N),
        )
        for a in amplitudes
    ]


def loop_work_markdown(mat: Material | str = "HyMu-80", rod: bool = False) -> str:
    """The docs table (Markdown): work per cycle, and each model's share of the saturated loop.

    ``rod=False``: the material's own loop (``N = 0``) at :data:`TABLE_AMPLITUDES_A_M`;
    ``rod=True``: a :data:`TABLE_ROD_M` rod (ellipsoid demagnetising factor) driven by the
    external field at :data:`ROD_AMPLITUDES_A_M`.
    """
    from magstab.numeric.demag import demag_factor

    mat = material(mat) if isinstance(mat, str) else mat
    if rod:
        L, d = TABLE_ROD_M
        N = demag_factor(L, d, "ellipsoid")
        rows = loop_work_table(mat, ROD_AMPLITUDES_A_M, N)
        what = (f"a rod {1e3 * L:g} mm long, {1e3 * d:g} mm across (demagnetising factor N = {N:.3g}, ellipsoid), "
                "driven by the external axial field")
    else:
        rows = loop_work_table(mat)
        what = "no demagnetisation (the material's own loop)"
    names = list(rows[0].work_J_m3)
    major = {k: 4.0 * mat.Hc * mat.Bs for k in names}  # the saturated loop oint H dB -> 4 Hc Bs
    head = "| H amplitude [A/m] | " + " | ".join(f"{k} [J/m³]" for k in names) + " | Rayleigh cube [J/m³] |"
    lines = [
        f"Material {mat.name}: H_c = {mat.Hc:g} A/m, B_r = {mat.Br:g} T, B_s = {mat.Bs:g} T, "
        f"mu_r_in = {mat.mu_r_in:g}; {what}; sine cycles, the "
        f"fourth after three settling ones. In brackets: the share of the saturated loop "
        f"4 H_c B_s = {4.0 * mat.Hc * mat.Bs:.3g} J/m³.",
        "",
        head,
        "|" + "---|" * (len(names) + 2),
    ]
    for r in rows:
        cells = [f"{r.work_J_m3[k]:.3g} ({100 * r.work_J_m3[k] / major[k]:.2g} %)" for k in names]
        lines.append(f"| {r.H_amp_A_m:g} | " + " | ".join(cells) + f" | {r.cube_J_m3:.3g} |")
    if rod:  # (the material table runs past Rayleigh's range, where the law has no saturation)
        lines += ["", _spread_sentence(rows)]
    return "\n".join(lines) + "\n"


#: The minor-loop laws of the table (the limiting loop is compared with these).
MINOR_LOOP_MODELS: tuple[str, ...] = ("flatley-henretty", "play", "rayleigh")


def _spread_sentence(rows: list[LoopWorkRow]) -> str:
    """How far the limiting loop is from the minor-loop laws, and those from one another, over the table."""
    ratios = [r.work_J_m3["limiting-loop"] / r.work_J_m3[k] for r in rows for k in MINOR_LOOP_MODELS
              if r.work_J_m3[k] > 0]
    among = [max(r.work_J_m3[k] for k in MINOR_LOOP_MODELS) / min(r.work_J_m3[k] for k in MINOR_LOOP_MODELS)
             for r in rows if min(r.work_J_m3[k] for k in MINOR_LOOP_MODELS) > 0]
    lo, hi = rows[0].H_amp_A_m, rows[-1].H_amp_A_m
    return (f"Between {lo:g} and {hi:g} A/m the limiting loop does {min(ratios):.2g} to {max(ratios):.3g} times the "
            f"work of the minor-loop laws ({', '.join(MINOR_LOOP_MODELS)}); those agree with one another within a "
            f"factor of {max(among):.2g}.")


#: The generated blocks of docs/passive.md: marker name -> generator.
DOC_BLOCKS: dict[str, Callable[[], str]] = {
    "loop-work-material": lambda: loop_work_markdown(rod=False),
    "loop-work-rod": lambda: loop_work_markdown(rod=True),
}


def render_blocks(text: str, blocks: dict[str, Callable[[], str]] = DOC_BLOCKS) -> str:
    """``text`` with each ``<!-- begin NAME -->`` ... ``<!-- end NAME -->`` block regenerated.

    Raises
    ------
    ValueError
        A block's markers are missing (the page and the generator would drift apart silently).
    """
    for name, make in blocks.items():
        begin, end = f"<!-- begin {name} -->", f"<!-- end {name} -->"
        i, j = text.find(begin), text.find(end)
        if i < 0 or j < i:
            raise ValueError(f"the page has no block {begin} ... {end}")
        text = text[: i + len(begin)] + "\n" + make() + text[j:]
    return text


if __name__ == "__main__":  # python -m magstab.numeric.loop_work docs/passive.md
    import sys
    from pathlib import Path

    page = Path(sys.argv[1])
    page.write_text(render_blocks(page.read_text()))
