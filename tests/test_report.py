"""Reports are well-formed, self-contained HTML with every string escaped."""

from __future__ import annotations

import base64
from html.parser import HTMLParser

import cv2
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from sedtrack.files import io
from sedtrack.reporting.html import Report, format_cell, versions

HOSTILE = '<script>alert("x")</script>&'
#: Elements HTML defines as empty: they have no end tag.
VOID = {"meta", "img", "br", "hr", "link", "input"}


class Checker(HTMLParser):
    """Records tags, text and attributes; fails on an end tag that closes the wrong element."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.tags, self.text, self.attrs = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs.extend(attrs)
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs.extend(attrs)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"</{tag}> closes {self.stack[-1:]}"
        self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)


def parse(page: str) -> Checker:
    checker = Checker()
    checker.feed(page)
    checker.close()
    assert checker.stack == [], f"unclosed: {checker.stack}"
    return checker


@pytest.fixture
def page(tmp_path):
    src = tmp_path / "input.csv"
    src.write_text("t,x\n0,1\n")
    fig = Figure(figsize=(3, 2))
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 1, 4])
    ax.set_title(HOSTILE)
    rep = Report(HOSTILE)
    rep.section(f"Fit {HOSTILE}")
    rep.text(HOSTILE)
    rep.table(pd.DataFrame({HOSTILE: [HOSTILE, "ok"], "value": [0.1 + 0.2, np.nan]}), HOSTILE)
    rep.figure(fig, caption=HOSTILE)
    rep.warning(f"fit did not converge {HOSTILE}")
    rep.link(HOSTILE, "run 1/report.html")
    rep.provenance([src], {"mu_f": 0.15, HOSTILE: HOSTILE})
    path = rep.write(tmp_path / "report.html")
    return path.read_text(encoding="utf-8"), src, fig


def test_report_is_well_formed_and_escapes_everything(page):
    html, _, _ = page
    checker = parse(html)
    assert "script" not in checker.tags
    text = "".join(checker.text)
    # the hostile string comes back as text: title, heading, paragraph, caption, header,
    # cell, figure caption, warning, link, parameter name and value
    assert text.count(HOSTILE) >= 10
    assert "<script>" not in html and "&lt;script&gt;" in html


def test_images_are_embedded_and_nothing_is_fetched(page):
    html, _, fig = page
    checker = parse(html)
    srcs = [v for k, v in checker.attrs if k == "src"]
    assert len(srcs) == 1 and srcs[0].startswith("data:image/png;base64,")
    png = base64.b64decode(srcs[0].split(",", 1)[1], validate=True)
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None and image.shape[0] > 50 and image.shape[1] > 50
    links = [v for k, v in checker.attrs if k in ("src", "href")]
    assert not any("://" in v or v.startswith("//") for v in links)
    assert "link" not in checker.tags  # no external style sheets or fonts


def test_provenance_records_versions_and_input_digests(page):
    html, src, _ = page
    text = "".join(parse(html).text)
    assert np.__version__ in text and pd.__version__ in text
    assert io.file_digest(src) in text
    assert set(versions()) >= {"python", "numpy", "scipy", "lmfit", "opencv-python-headless"}


def test_links_must_be_relative_and_png_must_be_png():
    rep = Report("x")
    with pytest.raises(ValueError, match="relative"):
        rep.link("x", "https://example.org/a.js")
    with pytest.raises(ValueError, match="PNG"):
        rep.png(b"GIF89a")


def test_cells_are_formatted_for_reading():
    assert format_cell(0.1 + 0.2) == "0.3"
    assert format_cell(float("nan")) == ""
    assert format_cell(3) == "3"
    assert format_cell(True) == "True"
    assert format_cell(None) == ""
