"""Subcommands of the symbolic layer (``magstab derive``); :mod:`magstab.cli` loads :data:`COMMAND_ADDERS`.

Each adder registers one parser and a handler that calls one public function; sympy is imported
inside the handler so that ``magstab --help`` stays fast.
"""

from __future__ import annotations

import argparse
from typing import Callable


def _derive_cmd(args: argparse.Namespace) -> int:
    # built on the Python API (imported here: the command line sits above it); magstab.cli has
    # already re-run this process with PYTHONHASHSEED=0, so the API derives in this process
    from magstab import api

    return api.derive(check=args.check, as_json=args.json, groups=args.group)


def _add_derive(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "derive",
        help="regenerate the symbolic derivations into symbolic/derived/",
        description=(
            "Derive every registered result with sympy and write symbolic/derived/<group>.json "
            "and <group>.md (deterministic: byte-identical on rerun)."
        ),
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--check",
        action="store_true",
        help="regenerate in memory; exit 1 naming every result whose committed artifact differs",
    )
    mode.add_argument(
        "--json", action="store_true", help="print {'results': {NAME: {...}}} to stdout, write nothing"
    )
    p.add_argument(
        "--group",
        action="append",
        metavar="GROUP",
        help="only this group (bdot, munin); may repeat. Default: all",
    )
    # sympy's printed output depends on the hash seed: magstab.cli re-runs the command with
    # PYTHONHASHSEED=0 when this flag is set
    p.set_defaults(func=_derive_cmd, needs_hashseed=True)


#: Read by :func:`magstab.cli.build_parser`.
COMMAND_ADDERS: list[Callable[[argparse._SubParsersAction], None]] = [_add_derive]
