"""``[control]``: the three laws, sampling and duty cycle; every invalid combination is refused
with the key, the value and what is allowed."""

from __future__ import annotations

import copy
import tomllib

import pytest

from magstab.errors import InputError
from magstab.numeric import torques as T
from magstab.validation.cases import config as C
from magstab.validation.cases.starter_cases import STARTERS


def case(control: dict, **run) -> dict:
    raw = tomllib.loads(STARTERS["active"])
    raw["control"] = control
    raw["run"].update(run)
    return copy.deepcopy(raw)


def test_choice_lists_come_from_the_numeric_registries() -> None:
    from magstab.numeric import field, hysteresis_kinds

    assert C.CONTROL_LAWS == tuple(T.CONTROL_LAWS) == ("bdot", "bdot-sign", "bcross", "bdot-normalized")
    assert C.SAMPLED_LAWS == T.sampled_laws() == ("bdot", "bdot-sign", "bdot-normalized")
    assert C.HYSTERESIS_MODELS == hysteresis_kinds.MODEL_KINDS
    assert set(C.FIELD_MODELS) <= set(field.FIELD_MODELS)
    assert "simplified-dipole" in C.FIELD_MODELS and "constant-field" not in C.FIELD_MODELS


def test_each_law_loads() -> None:
    c = C.config_from_dict(case({"law": "bdot-sign", "max_dipole_A_m2": 0.2})).control
    assert (c.law, c.gain, c.max_dipole_A_m2, c.sampled, c.continuous_bdot) == ("bdot-sign", None, 0.2, False, False)
    c = C.config_from_dict(case({"law": "bcross", "gain": 2e-3})).control
    assert (c.law, c.gain, c.continuous_bdot) == ("bcross", 2e-3, False)
    c = C.config_from_dict(case({"law": "bdot", "gain": 1e4, "sample_period_s": 1.0, "duty_cycle": 0.5}, step_s=0.1)).control
    assert (c.sample_period_s, c.duty_cycle, c.sampled, c.continuous_bdot) == (1.0, 0.5, True, False)
    c = C.config_from_dict(case({"law": "bdot-sign", "max_dipole_A_m2": 0.2, "sample_period_s": 2.0}, step_s=0.5)).control
    assert c.duty_cycle == 1.0
    assert C.config_from_dict(case({"law": "bdot", "gain": 1e4})).control.continuous_bdot


@pytest.mark.parametrize(
    "control, run, match",
    [
        ({"law": "pd", "gain": 1.0}, {}, r"control\.law.*'pd'.*bdot"),
        ({"law": "bdot-sign", "gain": 1.0, "max_dipole_A_m2": 0.2}, {}, r"control\.gain.*bdot-sign"),
        ({"law": "bdot-sign"}, {}, r"control\.max_dipole_A_m2.*bdot-sign"),
        ({"law": "bcross"}, {}, r"control\.gain"),
        ({"law": "bcross", "gain": 1e-3, "sample_period_s": 1.0}, {}, r"control\.sample_period_s.*bcross"),
        ({"law": "bdot", "gain": 1e4, "duty_cycle": 0.5}, {}, r"control\.duty_cycle.*sample_period_s"),
        ({"law": "bdot", "gain": 1e4, "sample_period_s": 1.0, "duty_cycle": 0.0}, {"step_s": 0.1}, r"control\.duty_cycle"),
        ({"law": "bdot", "gain": 1e4, "sample_period_s": 1.0, "duty_cycle": 1.5}, {"step_s": 0.1}, r"control\.duty_cycle"),
        ({"law": "bdot", "gain": 1e4, "sample_period_s": 1.0}, {"step_s": 0.0005}, r"run\.step_s = 0\.0005 s: allowed: at least 1e-3 of control\.sample_period_s"),
        ({"law": "bdot", "gain": 1e4, "sample_period_s": 0.5, "duty_cycle": 0.75}, {"step_s": 4.0}, r"run\.step_s = 4 s: allowed: a step that holds at most 15 switching instants; this one holds up to 16.*duty_cycle = 0\.75"),
        ({"law": "bdot-sign", "max_dipole_A_m2": 0.2}, {"integrator": "adaptive"}, r"run\.integrator.*bdot-sign"),
        ({"law": "bdot", "gain": 1e4, "sample_period_s": 1.0}, {"integrator": "adaptive", "step_s": 0.5}, r"run\.integrator.*sampled"),
    ],
)
def test_invalid_combinations_name_key_value_and_what_is_allowed(control, run, match) -> None:
    with pytest.raises(InputError, match=match):
        C.config_from_dict(case(control, **run))


def test_derived_eps_only_for_the_bdot_gain() -> None:
    assert "eps_direct" in C.config_from_dict(case({"law": "bdot", "gain": 1e4})).derived()
    assert "eps_direct" not in C.config_from_dict(case({"law": "bcross", "gain": 1e-3})).derived()


def test_a_law_without_a_gain_takes_its_default_gain_rule_generically() -> None:
    """``default_gain_rule`` is the law's: config computes the rule's middle for any law naming one
    (no law-name test), a given gain wins, and a law without a default rule still requires its gain."""
    from magstab.validation.gain_rules import GAIN_RULES

    cfg = C.config_from_dict(case({"law": "bdot-normalized"}))
    rule = GAIN_RULES[T.BDotNormalized.default_gain_rule](cfg)
    assert cfg.control.gain_from_rule and cfg.control.term.gain == pytest.approx(0.5 * (rule["k_min"] + rule["k_max"]))
    given = C.config_from_dict(case({"law": "bdot-normalized", "gain": 2e-6}))
    assert not given.control.gain_from_rule and given.control.term.gain == 2e-6
    assert given.control.to_dict()["gain_from_rule"] is False
    assert T.BDot.default_gain_rule is None and T.BCross.default_gain_rule is None
    with pytest.raises(InputError, match="missing key 'control.gain', required by control.law = 'bcross'"):
        C.config_from_dict(case({"law": "bcross"}))
    with pytest.raises(InputError, match="gain = None: required when the law is built directly"):
        T.control_law("bdot-normalized")  # the numeric builder has no case to take a rule's gain from
