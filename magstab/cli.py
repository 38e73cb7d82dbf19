"""The ``magstab`` command line: parses arguments and calls one public function per command.

Commands are registered in :data:`COMMANDS` as (module, function) so that ``magstab --help``
does not import sympy, casadi or rerun.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.abc
import os
import sys
from typing import Callable, Sequence

from magstab.errors import InputError

#: Exit codes shared by all commands.
EXIT_OK = 0
EXIT_FAILED = 1  # something magstab asserts failed (a check, a refuted claim that must hold)
EXIT_USAGE = 2  # bad input: config, arguments


#: The modules whose ``COMMAND_ADDERS`` make the command line, one per layer, in this order.
#: Each adder registers one subcommand; every adder is the same kind of function, so adding a
#: command means adding an adder to its layer's ``commands.py``.
COMMAND_MODULES: tuple[str, ...] = (
    "magstab.symbolic.commands",
    "magstab.validation.commands",
    "magstab.reports.commands",
)


def command_adders() -> list[Callable[[argparse._SubParsersAction], None]]:
    """Every layer's subcommand adders (a layer that is not installed is skipped)."""
    adders: list[Callable[[argparse._SubParsersAction], None]] = []
    for mod in COMMAND_MODULES:
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
            continue
        adders += list(m.COMMAND_ADDERS)
    return adders


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (every command has ``--help``)."""
    parser = argparse.ArgumentParser(
        prog="magstab",
        description=(
            "Magnetic attitude control analysis: symbolic derivations (sympy), compiled numerics "
            "(casadi -> C), validation against full simulations (rerun, MCAP) and reports."
        ),
    )
    from magstab.version import __version__

    parser.add_argument("--version", action="version", version=f"magstab {__version__}")
    parser.add_argument(
        "--cache-dir",
        metavar="DIR",
        help="folder for compiled code (default: $MAGSTAB_CACHE_DIR or ~/.cache/magstab)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for add in command_adders():
        add(sub)
    return parser


def _reexec_with_hashseed(argv: Sequence[str]) -> None:
    """Re-run this command with PYTHONHASHSEED=0 so that sympy's output is reproducible."""
    if os.environ.get("PYTHONHASHSEED") == "0":
        return
    env = dict(os.environ, PYTHONHASHSEED="0")
    os.execve(sys.executable, [sys.executable, "-m", "magstab.cli", *argv], env)


class _NoPandas(importlib.abc.MetaPathFinder):
    """Import finder that answers ``import pandas`` with ModuleNotFoundError (see below)."""

    def find_spec(self, fullname: str, path=None, target=None):  # noqa: D102  (importlib protocol)
        if fullname == "pandas" or fullname.startswith("pandas."):
            raise ModuleNotFoundError("the magstab command does not import pandas", name=fullname)
        return None


def _skip_pandas_probe() -> None:
    """Make ``import pandas`` fail fast in this process, unless pandas is already imported.

    pyarrow (rerun's log encoder, the sweeps' Parquet) imports pandas the first time it converts
    anything -- only to ask whether the input is a pandas object -- which costs 0.5-1.5 s of a
    ``magstab simulate`` whose integration takes about 1 s.  magstab never passes pandas objects
    and never imports pandas, so a process that is the ``magstab`` command skips that probe: an
    import finder raises ModuleNotFoundError for pandas, which pyarrow takes as "not installed"
    (a ``None`` in ``sys.modules`` is not enough: pyarrow's compiled import reads it back as a
    module).  Only for the console script's own process (``main()`` without ``argv``), never for
    a caller of :func:`main` that may use pandas itself.
    """
    if "pandas" not in sys.modules and not any(isinstance(f, _NoPandas) for f in sys.meta_path):
        sys.meta_path.insert(0, _NoPandas())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``magstab`` console script."""
    if argv is None:
        _skip_pandas_probe()
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.cache_dir:
        os.environ["MAGSTAB_CACHE_DIR"] = os.path.abspath(args.cache_dir)
    if getattr(args, "needs_hashseed", False):
        _reexec_with_hashseed(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"magstab {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"magstab {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
