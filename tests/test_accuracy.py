"""The accuracy-versus-time study is assembled in the stated order from its sections."""

import pytest

from sedtrack.reporting.accuracy import assemble


def test_sections_in_order_unknown_last(tmp_path):
    sec = tmp_path / "accuracy"
    sec.mkdir()
    for name in ("zeta", "tracking", "hydrodynamics"):
        (sec / f"{name}.md").write_text(f"## {name}\n")
    text = assemble(tmp_path).read_text()
    assert text.index("## hydrodynamics") < text.index("## tracking") < text.index("## zeta")


def test_no_sections_is_an_error_that_says_what_to_run(tmp_path):
    (tmp_path / "accuracy").mkdir()
    with pytest.raises(ValueError, match="make bench"):
        assemble(tmp_path)
