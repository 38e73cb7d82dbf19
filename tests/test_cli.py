"""The command line: every command has --help; bad input exits 2 with a message naming it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from magstab.cli import build_parser


def _commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return sorted(sub.choices)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "magstab.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_top_level_help_lists_commands() -> None:
    out = _run("--help")
    assert out.returncode == 0
    for cmd in _commands():
        assert cmd in out.stdout


@pytest.mark.parametrize("cmd", _commands())
def test_every_command_has_help(cmd: str) -> None:
    out = _run(cmd, "--help")
    assert out.returncode == 0, out.stderr
    assert "usage: magstab " + cmd in out.stdout


def test_unknown_derive_group_exits_2_naming_it() -> None:
    out = _run("derive", "--json", "--group", "nonsense")
    assert out.returncode == 2
    assert "'nonsense'" in out.stderr and "allowed" in out.stderr


def test_commands_are_added_one_way_by_each_layers_commands_module() -> None:
    """Every subcommand comes from a COMMAND_ADDERS list of a layer's commands.py, and no other module
    registers a parser (argparse code lives only there and in magstab/cli.py)."""
    import importlib
    import re
    from pathlib import Path

    from magstab import cli

    repo = Path(__file__).resolve().parents[1]
    seen = []
    for mod in cli.COMMAND_MODULES:
        m = importlib.import_module(mod)
        assert m.COMMAND_ADDERS, mod
        seen += m.COMMAND_ADDERS
    assert seen == cli.command_adders()
    registering = [str(p.relative_to(repo)) for folder in ("symbolic", "numeric", "validation", "reports", "magstab")
                   for p in (repo / folder).rglob("*.py")
                   if "node_modules" not in p.parts and p.name != "commands.py" and p != repo / "magstab" / "cli.py"
                   and re.search(r"\.add_parser\(|\.add_subparsers\(|\bset_defaults\(func=", p.read_text(encoding="utf-8"))]
    assert registering == [], f"subcommands registered outside a layer's commands.py: {registering}"


def test_help_imports_no_sympy_casadi_or_rerun() -> None:
    """Building the whole parser (every layer's adders) stays light: the handlers import the numerics."""
    code = ("import sys; from magstab.cli import build_parser; build_parser(); "
            "print(sorted(m for m in ('sympy', 'casadi', 'rerun', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_the_command_process_imports_no_pandas(tmp_path) -> None:
    """pyarrow would import pandas (0.5-1.5 s) only to probe its inputs; the magstab process skips it
    and still writes its logs."""
    import re
    import subprocess
    import sys

    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "magstab.cli", "simulate", "bdot-polar-75-direct",
                           "--orbits", "0.05", "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode in (0, 1), proc.stderr[-2000:]
    assert (out / "run.rrd").stat().st_size > 0 and (out / "run.mcap").stat().st_size > 0
    assert "pyarrow" in proc.stderr  # the logs went through pyarrow ...
    # ... without importing pandas (pyarrow's probe shows as one failed "pandas" line of a few us)
    assert not re.search(r"\|\s+pandas\.", proc.stderr, re.M)


def test_simulate_report_and_derive_are_built_on_the_api(tmp_path, monkeypatch) -> None:
    """One path: the commands call magstab.api (load, simulate, report, derive), not the library
    functions beside it. simulate runs for real through a spy; report and derive are stopped at the
    API (their own tests run them whole)."""
    from magstab import api, cli

    calls: list[tuple[str, object]] = []
    real_simulate = api.simulate

    def spy_simulate(case, out_dir=None, **kw):
        calls.append(("simulate", case.name))
        return real_simulate(case, out_dir, **kw)

    monkeypatch.setattr(api, "simulate", spy_simulate)
    monkeypatch.setattr(api, "report", lambda case, out_dir, **kw: calls.append(("report", case.name)) or [])
    monkeypatch.setattr(api, "derive", lambda **kw: calls.append(("derive", kw)) or 0)
    monkeypatch.setenv("PYTHONHASHSEED", "0")  # derive would otherwise re-run this process
    rc = cli.main(["simulate", "bdot-polar-75-direct", "--orbits", "0.05", "--out", str(tmp_path / "sim"),
                   "--format", "mcap"])
    assert rc in (0, 1) and (tmp_path / "sim" / "summary.json").is_file()
    assert cli.main(["report", "bdot-polar-75-direct", "--out", str(tmp_path / "rep")]) == 0
    assert cli.main(["derive", "--check", "--group", "bdot"]) == 0
    assert calls == [("simulate", "bdot-polar-75-direct"), ("report", "bdot-polar-75-direct"),
                     ("derive", {"check": True, "as_json": False, "groups": ["bdot"]})]


def test_sweep_is_built_on_the_api(tmp_path, monkeypatch) -> None:
    """magstab sweep calls magstab.api.sweep with the arguments it parsed (stopped at the API: the sweep's
    own tests run it whole)."""
    from magstab import api, cli

    seen: list[tuple] = []

    def spy(case, vary, out_dir, **kw):
        seen.append((case, list(vary), str(out_dir), kw["runs"], kw["seed"]))
        from pathlib import Path

        return api.Sweep("x", Path(out_dir), {"ok": 3, "diverged": 0, "failed": 0}, 3, None)

    monkeypatch.setattr(api, "sweep", spy)
    rc = cli.main(["sweep", "bdot-polar-75-direct", "--vary", "control.gain=±5%", "--runs", "3", "--seed", "4",
                   "--out", str(tmp_path / "sw")])
    assert rc == 0
    assert seen == [("bdot-polar-75-direct", ["control.gain=±5%"], str(tmp_path / "sw"), 3, 4)]
