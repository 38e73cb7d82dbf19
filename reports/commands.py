"""Subcommands of the reports layer (``magstab report``); :mod:`magstab.cli` loads :data:`COMMAND_ADDERS`.

The handler is built on the Python API (:func:`magstab.api.load`, :func:`magstab.api.report`),
imported inside it: the command line sits above the API, whichever layer holds its parser.
"""

from __future__ import annotations

import argparse
from typing import Callable

from magstab.validation.runs.output_folder import add_force_argument


def _report_cmd(args: argparse.Namespace) -> int:
    import sys

    from magstab import api
    from magstab.validation.runs.output_folder import OutputFolder
    from magstab.validation.runs.interrupts import stop_on_signals

    folder = OutputFolder(args.out, force=args.force, command="report")  # checked before any work
    case = api.load(args.config)
    with stop_on_signals("report") as stop:
        paths = api.report(case, folder, should_stop=stop)
    for p in paths:
        if p.name in ("report.html", "report.md", "margins.json"):
            print(f"wrote {p}")
    if stop():
        print(f"report: interrupted ({stop.signal_name}); the finished parts are in {folder.path}, and the report "
              "lists what did not run", file=sys.stderr)
        return 130
    return 0


def _add_report(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="stability-margin report of a satellite case (HTML, Markdown, margins.json)",
        description=(
            "Write DIR/report.html (self-contained), DIR/report.md and DIR/margins.json for one "
            "satellite case file (or shipped scenario name). Active cases: final spin axis and its "
            "stability (Routh-Hurwitz, eigenvalues), distance to the stability boundary, exponents "
            "against the gain, periodic final motion. Passive cases: eta, delta, forced motion, "
            "transient decay, rod design checks."
        ),
    )
    p.add_argument("config", metavar="CONFIG", help="case file (TOML) or scenario name")
    p.add_argument("-o", "--out", required=True, metavar="DIR",
                   help="output folder (new or empty; written when complete)")
    add_force_argument(p)
    p.set_defaults(func=_report_cmd)


COMMAND_ADDERS: list[Callable[[argparse._SubParsersAction], None]] = [_add_report]
