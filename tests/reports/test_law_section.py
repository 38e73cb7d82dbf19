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
