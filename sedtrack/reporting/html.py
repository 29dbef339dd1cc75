"""Self-contained HTML reports: one per experiment and one per batch.

A :class:`Report` is assembled from sections of text, tables (pandas DataFrames),
matplotlib figures (embedded as base64 PNG data URIs), warnings and a provenance
block (versions of sedtrack and its numerical stack, hashes of the inputs, the
parameters).  The page fetches nothing: no scripts, no fonts, no remote images, the
style sheet is inline.  Every piece of text, including titles, column names and
cells, is HTML-escaped, so a report can show any string a folder or a table holds.
"""

from __future__ import annotations

import base64
import html
import io as _bytes_io
import os
import platform
import sys
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from importlib import metadata
from numbers import Real
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from sedtrack.files import io

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Distributions whose versions every report records, as pip names them.
PROVENANCE_PACKAGES = (
    "sedtrack",
    "numpy",
    "scipy",
    "pandas",
    "matplotlib",
    "lmfit",
    "opencv-python-headless",
)

#: Tables with more rows than this are collapsed (a click opens them).
COLLAPSE_ROWS = 12

STYLE = """
body { font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em;
       color: #222; }
.scroll { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 90%; }
details { margin: 0.5em 0 1.5em; }
summary { cursor: pointer; font-style: italic; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }
th { background: #eee; }
td.text { text-align: left; }
.caption { font-style: italic; margin: 0.5em 0 0; }
.warning { background: #fff3cd; border-left: 4px solid #c90; padding: 0.4em 0.8em; }
.summary li { margin: 0.3em 0; }
.summary .verdict { font-weight: bold; }
.summary .fail .verdict, .summary .record .verdict { color: #a00; }
.summary .pass .verdict { color: #060; }
figure { margin: 1em 0; }
img { max-width: 100%; }
"""


def esc(text: Any) -> str:
    """``text`` as HTML-escaped text (quotes included, so it is safe in attributes)."""
    return html.escape(str(text), quote=True)


def format_cell(value: Any) -> str:
    """A table cell's text: floats to 6 significant digits, NaN as an empty cell."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return "" if value is None else str(value)
    if pd.isna(value):
        return ""
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def table_html(
    df: pd.DataFrame,
    caption: str = "",
    links: Mapping[str, Iterable[str | None]] | None = None,
    collapse: bool | None = None,
) -> str:
    """An escaped HTML table of ``df`` (its index is not shown; reset it to keep it).

    The table scrolls sideways inside its own box, so a wide table never widens the page;
    one of more than :data:`COLLAPSE_ROWS` rows (or any, with ``collapse``) is collapsed
    under its caption.  ``links``
    maps a column to one relative href per row (None: no link), shown as links.
    """
    head = "".join(f"<th>{esc(c)}</th>" for c in df.columns)
    hrefs = {c: list(h) for c, h in (links or {}).items()}
    for c, h in hrefs.items():
        if c not in df.columns or len(h) != len(df):
            raise ValueError(f"links[{c!r}]: need one href per row of a column of the table")
        for href in h:
            if href is not None and ("://" in href or href.startswith("//")):
                raise ValueError(f"href = {href!r}: a report links only to relative paths")
    rows = []
    for i, row in enumerate(df.itertuples(index=False)):
        cells = []
        for col, v in zip(df.columns, row, strict=True):
            cls = "" if isinstance(v, Real) and not isinstance(v, bool) else ' class="text"'
            text = esc(format_cell(v))
            href = hrefs[col][i] if col in hrefs else None
            if href is not None:
                text = f'<a href="{esc(href)}">{text}</a>'
            cells.append(f"<td{cls}>{text}</td>")
        rows.append(f"<tr>{''.join(cells)}</tr>")
    table = f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
    if collapse or (collapse is None and len(df) > COLLAPSE_ROWS):
        label = f"{caption} ({len(df)} rows; click to show)" if caption else f"{len(df)} rows"
        return (
            f'<details><summary>{esc(label)}</summary><div class="scroll">{table}</div></details>'
        )
    cap = f'<p class="caption">{esc(caption)}</p>' if caption else ""
    return f'{cap}<div class="scroll">{table}</div>'


def figure_png(fig: Figure, dpi: int = 100) -> bytes:
    """A matplotlib figure rendered to PNG bytes (the caller keeps and closes ``fig``)."""
    buf = _bytes_io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def versions() -> dict[str, str]:
    """Versions of Python, the platform and :data:`PROVENANCE_PACKAGES`."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in PROVENANCE_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


class Report:
    """An HTML report built section by section.

    Examples
    --------
    >>> rep = Report("Run 3")
    >>> rep.section("Fit")
    >>> rep.table(pd.DataFrame({"parameter": ["mu_f"], "value": [0.15]}))
    >>> page = rep.html()
    """

    def __init__(self, title: str):
        self.title = title
        self._parts: list[str] = []
        self._summary = ""
        self._open = False

    def summary(self, lines: Iterable[tuple[str, str]]) -> None:
        """The summary at the top of the page, whatever is added after: one item per
        ``(verdict, text)``; the verdict (``measured``, ``result``, ``pass``, ``fail``,
        ``record instead``, ``note``) leads the item in bold."""
        items = "".join(
            f'<li class="{esc(v.split()[0])}"><span class="verdict">{esc(v.capitalize())}:'
            f"</span> {esc(t)}</li>"
            for v, t in lines
        )
        self._summary = f'<section class="summary"><h2>Summary</h2><ul>{items}</ul></section>'

    def section(self, title: str) -> None:
        """Start a new section headed ``title``."""
        self._close()
        self._parts.append(f"<section><h2>{esc(title)}</h2>")
        self._open = True

    def text(self, text: str) -> None:
        """A paragraph of plain text."""
        self._parts.append(f"<p>{esc(text)}</p>")

    def link(self, text: str, href: str) -> None:
        """A paragraph holding one link to a relative path (another report, a CSV)."""
        if "://" in href or href.startswith("//"):
            raise ValueError(f"href = {href!r}: a report links only to relative paths")
        self._parts.append(f'<p><a href="{esc(href)}">{esc(text)}</a></p>')

    def table(
        self,
        df: pd.DataFrame,
        caption: str = "",
        links: Mapping[str, Iterable[str | None]] | None = None,
        collapse: bool | None = None,
    ) -> None:
        """A table of ``df``, every cell escaped (:func:`table_html`; ``links``: a column's
        cells as links to relative paths; ``collapse``: folded under its caption)."""
        self._parts.append(table_html(df, caption, links, collapse))

    def figure(self, fig: Figure, caption: str = "") -> None:
        """A matplotlib figure, embedded as a PNG data URI."""
        self.png(figure_png(fig), caption)

    def png(self, data: bytes, caption: str = "") -> None:
        """PNG bytes, embedded as a data URI."""
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            raise ValueError("png: the bytes are not a PNG image")
        uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        cap = f"<figcaption>{esc(caption)}</figcaption>" if caption else ""
        self._parts.append(f'<figure><img src="{uri}" alt="{esc(caption)}">{cap}</figure>')

    def warning(self, text: str) -> None:
        """A highlighted warning (a failed folder, a fit that did not converge)."""
        self._parts.append(f'<p class="warning">{esc(text)}</p>')

    def provenance(
        self,
        inputs: Mapping[str, str] | Iterable[str | os.PathLike] = (),
        parameters: Mapping[str, Any] | None = None,
    ) -> None:
        """The provenance section: versions, input hashes (SHA-256) and parameters.

        ``inputs`` is either paths (hashed here with :func:`sedtrack.files.io.file_digest`)
        or a mapping path -> digest already computed (for example from a stamp).
        """
        if not isinstance(inputs, Mapping):
            inputs = {str(p): io.file_digest(p) for p in inputs}
        self.section("Provenance")
        self._parts.append(
            f'<p>Generated <span id="generated">{esc(datetime.now(UTC).isoformat())}</span>'
            " by sedtrack.</p>"
        )
        self.table(
            pd.DataFrame(sorted(versions().items()), columns=["package", "version"]), "Versions"
        )
        if inputs:
            self.table(
                pd.DataFrame(sorted(inputs.items()), columns=["input", "digest"]),
                "Inputs (SHA-256 of name and bytes, sedtrack.files.io.file_digest)",
            )
        if parameters:
            self.table(
                pd.DataFrame(
                    sorted((str(k), format_cell(v)) for k, v in parameters.items()),
                    columns=["parameter", "value"],
                ),
                "Parameters",
            )

    def _close(self) -> None:
        if self._open:
            self._parts.append("</section>")
            self._open = False

    def html(self) -> str:
        """The whole page."""
        self._close()
        return (
            '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{esc(self.title)}</title><style>{STYLE}</style></head>"
            f"<body><h1>{esc(self.title)}</h1>{self._summary}{''.join(self._parts)}</body></html>\n"
        )

    def write(self, path: str | os.PathLike) -> Path:
        """Write the page atomically to ``path``; return the path."""
        return io.write_text(path, self.html())


#: The per-experiment report's file name, in each member's output folder.
EXPERIMENT_REPORT = "report.html"
