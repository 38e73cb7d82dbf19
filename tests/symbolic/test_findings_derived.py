"""docs/findings-derived.md is generated from the committed artifacts and measurements, never typed."""

from __future__ import annotations

from magstab.symbolic import findings_derived


def test_committed_page_is_the_generated_one() -> None:
    assert findings_derived.DOC.is_file()  # check_doc passes without a page (an installed package)
    assert findings_derived.check_doc(), "docs/findings-derived.md is stale: run `magstab derive`"


def test_page_quotes_no_unrecorded_number() -> None:
    assert "not recorded" not in findings_derived.render()


def test_module_documented(assert_module_documented) -> None:
    assert_module_documented("magstab.symbolic.findings_derived")
