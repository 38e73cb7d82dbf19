"""The report section of the new control laws (reports/law_section.py)."""

from __future__ import annotations

from magstab.reports.law_section import law_section
from magstab.validation.claims import Claim
from magstab.validation.document import Document
from magstab.validation.law_claims import case


def _md(sec) -> str:
    d = Document("t")
    d.add(sec)
    return d.to_markdown()


def test_module_documented(assert_module_documented):
    assert_module_documented("magstab.reports.law_section")


def test_sections_per_law_with_units():
    b = _md(law_section(case("b", control={"law": "bcross", "gain": 1e-7}, inclination_deg=75.0)))
    assert "time constant" in b and " h = " in b and "orbits" in b and "final rate" in b
    s = _md(law_section(case("s", control={"law": "bdot-sign", "max_dipole_A_m2": 3e-4, "sample_period_s": 10.0,
                                           "duty_cycle": 0.5})))
    assert "largest damped rate" in s and "deg/s" in s and "detumble" in s and "N m" in s
    assert law_section(case("c", control={"law": "bdot", "gain": 15.0})) is None


def test_claims_shown():
    cfg = case("b", control={"law": "bcross", "gain": 1e-7})
    c = Claim(name="bcross.averaged.det", case="b", prediction=0.0, simulation=0.1, tolerance=0.2, verdict="confirmed",
              reason="ok", quantity="q", statistic="max", basis="b", origin="magstab")
    assert "confirmed" in _md(law_section(cfg, [c]))


def test_continuous_sign_law_says_the_field_line_trap() -> None:
    s = _md(law_section(case("t", control={"law": "bdot-sign", "max_dipole_A_m2": 3e-4}, inclination_deg=51.6)))
    assert "field-line trap" in s and "deg/s" in s and "cone angle" in s and "not derived" in s


def test_sampled_sign_law_gives_the_derived_trap_lifetime_at_duty_one() -> None:
    """The sampled sign law's trap lifetime is field_line_trap.lifetime with the loop delay T_s (duty 1) in hours and
    orbits; below duty 1 (not checked against runs) the row says it does not apply."""
    one = _md(law_section(case("s1", control={"law": "bdot-sign", "max_dipole_A_m2": 0.2, "sample_period_s": 1.0},
                               inclination_deg=51.6)))
    assert "trapped spin: lifetime (sampled law)" in one and "orbits from" in one and "τ_d = 1 s" in one
    half = _md(law_section(case("s2", control={"law": "bdot-sign", "max_dipole_A_m2": 0.2, "sample_period_s": 2.0,
                                               "duty_cycle": 0.5}, inclination_deg=51.6)))
    assert "does not apply: derived and checked for duty 1 only" in half
