"""The munin group's artifacts: complete, consistent verdicts, byte-stable regeneration."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


from magstab.symbolic import registry

REQUIRED = [
    "munin.magnetic_frame.h", "munin.magnetic_frame.Phi", "munin.params.eta", "munin.params.eps", "munin.params.nu",
    "munin.averaged.general", "munin.averaged.two_rods", "munin.averaged.two_rods_nu", "munin.c1.integrals",
    "munin.c1.rate", "munin.c1.cone_quadrature", "munin.theta.cone", "munin.rods.demagnetisation",
    "munin.rods.apparent_permeability", "munin.rods.magnet_field_along_rod", "munin.rods.field_maximum_position",
    "munin.rods.main_loop_area", "munin.rods.t_fin", "munin.rods.rayleigh_loop_area",
]


def test_committed_artifact_has_required_results():
    data = json.loads((registry.DERIVED_DIR / "munin.json").read_text(encoding="utf-8"))["results"]
    for name in REQUIRED:
        assert name in data, name
        rec = data[name]
        assert rec["verdict"] in registry.VERDICTS
        if rec["verdict"] in ("misprint", "disagrees"):
            assert rec["note"] and rec["paper"], f"{name}: a verdict against the print needs the print and a note"


def test_every_committed_expression_parses_back():
    data = json.loads((registry.DERIVED_DIR / "munin.json").read_text(encoding="utf-8"))["results"]
    for name in data:
        registry.load(name)


def test_nu_cancellation_artifact_is_zero():
    m = registry.load("munin.averaged.two_rods_nu")
    assert all(x == 0 for x in m)


@pytest.mark.slow
def test_derive_check_passes_for_munin():
    """Regenerating the group gives the committed bytes (runs the whole derivation: 69 s in the
    fast suite on 2 workers). Slow set: CI runs it (``make test-slow``), as it runs
    ``test_derive_check_all_groups_passes``, which checks this group too; the fast set checks
    ``derive --check`` on the bdot group (test_derive_cli), and ``validate`` checks every group."""
    env = dict(os.environ, PYTHONHASHSEED="0")
    out = subprocess.run([sys.executable, "-m", "magstab.cli", "derive", "--check", "--group", "munin"],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
