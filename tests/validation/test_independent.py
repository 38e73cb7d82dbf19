"""The independent numpy right-hand side agrees with the compiled model, and would see a slip."""

from __future__ import annotations

import numpy as np
import pytest

from magstab.validation import independent as I
from magstab.validation.cases.config import load_config


@pytest.mark.parametrize("name", ["bdot-polar-75-direct", "bdot-polar-75-inclined", "bdot-60-direct-gg", "munin-planar-eta120"])
def test_independent_model_agrees_with_the_compiled_one(name: str) -> None:
    rec = I.compare_case(load_config(name), orbits=0.1)
    assert rec["ok"] is True, rec
    assert rec["max_state_difference"] < I.TOLERANCE


def test_cone_field_case_agrees() -> None:
    from magstab.validation.validate import derived_case

    rec = I.compare_case(derived_case("bdot-polar-75-cone"), orbits=0.1)
    assert rec["ok"] is True, rec


def test_rod_cases_are_reported_not_covered() -> None:
    rec = I.compare_case(load_config("munin-5.2-final"), orbits=0.1)
    assert rec["ok"] is None and "not covered" in rec["note"]


def test_the_comparison_can_fail() -> None:
    """A model slip (the gravity gradient's sign) shows up far above the tolerance."""
    cfg = load_config("bdot-60-direct-gg")
    model, _ = I.model_for(cfg)
    orig = model.rhs

    def slipped(t, x):
        d = orig(t, x)
        model.gravity_gradient = False
        d0 = orig(t, x)
        model.gravity_gradient = True
        return d0 - (d - d0)  # gravity-gradient torque with the opposite sign

    model.rhs = slipped  # type: ignore[method-assign]
    x0 = np.r_[1.0, 0.0, 0.0, 0.0, 1e-3, 2e-3, 3e-3]
    good, _ = I.model_for(cfg)
    t_good, x_good = good.rk4(x0, 600.0, 1.0, 60)
    t_bad, x_bad = model.rk4(x0, 600.0, 1.0, 60)
    assert np.max(np.abs(x_bad - x_good)) > 1e3 * I.TOLERANCE


def test_bad_length_is_an_input_error() -> None:
    from magstab.errors import InputError

    with pytest.raises(InputError):
        I.compare_case(load_config("bdot-polar-75-direct"), orbits=-1.0)
