"""magstab: analysis of magnetic attitude control of small satellites.

The Python API (:mod:`magstab.api`, documented in docs/api.md)::

    import magstab
    case = magstab.load("examples/cubesat-6u-sso.toml").with_values({"control.gain": 4e4})
    run = magstab.simulate(case, orbits=10)
    run.answers, run.series_frame(), run.verdicts_frame()
    magstab.report(case, "out/report")
    magstab.sweep(case, ["control.gain=±15%"], "out/mc", runs=100).frame()

The distribution installs five import packages:

- :mod:`magstab.symbolic` -- sympy models, linearisation, averaging, periodic solutions;
- :mod:`magstab.numeric` -- sympy -> casadi -> C, full nonlinear models, integrators;
- :mod:`magstab.validation` -- configs, full simulations against predictions, rerun/MCAP logs;
- :mod:`magstab.reports` -- stability-margin reports;
- :mod:`magstab.cli` -- the thin ``magstab`` command line.

Imports point one way: symbolic <- numeric <- validation <- reports <- api, cli.  The API's names
are loaded on first use, so ``import magstab`` (and ``magstab --help``) stays cheap.
"""

from __future__ import annotations

from typing import Any

from magstab.version import __version__

#: The API's names, loaded from :mod:`magstab.api` on first use.
API = ("Case", "Run", "Sweep", "load", "build", "simulate", "sweep", "derive", "report", "scenarios")

__all__ = ["__version__", *API]


def __getattr__(name: str) -> Any:
    if name in API:
        from magstab import api

        return getattr(api, name)
    raise AttributeError(f"module 'magstab' has no attribute {name!r}")
