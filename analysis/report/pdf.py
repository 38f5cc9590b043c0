"""Write a :class:`~analysis.report.document.Report` as a PDF with matplotlib alone.

Why matplotlib's ``PdfPages`` rather than an HTML-to-PDF engine (WeasyPrint,
a headless browser) or ReportLab: it is already a dependency, it is pure
Python with no system libraries (Cairo, Pango, a browser) to install, and it
behaves the same on every platform, so ``crawlergrip report`` works wherever
the toolkit does. The price is a simple layout engine: this module flows
headings, wrapped paragraphs, notes, tables and the already rendered figure
PNGs down A4 pages, starting a new page when the next block does not fit.
The content is exactly the HTML's: both writers read the same records.
"""

from __future__ import annotations

import io
import textwrap
from pathlib import Path

from .document import FigureItem, Note, Report, Section, Table

__all__ = ["write_pdf"]

_PAGE_W, _PAGE_H = 8.27, 11.69  # A4, inches
_MARGIN = 0.75
_USABLE_W = _PAGE_W - 2 * _MARGIN
_INK = "#1d2430"
_MUTED = "#5b6575"
_ACCENT = "#1f5f9e"


def _chars_per_line(size: float, width_in: float = _USABLE_W) -> int:
    # Helvetica averages about half an em per character.
    return max(20, int(width_in * 72 / (size * 0.5)))


class _Flow:
    """A cursor flowing blocks down pages of a ``PdfPages`` file."""

    def __init__(self, pdf, footer: str):
        self.pdf = pdf
        self.footer = footer
        self.fig = None
        self.page = 0
        self.y = 0.0  # inches from the top of the page

    # -- pages -----------------------------------------------------------------
    def new_page(self) -> None:
        from matplotlib.figure import Figure

        self.finish_page()
        # A bare Figure (no pyplot): pages never show up in a notebook or a window.
        self.fig = Figure(figsize=(_PAGE_W, _PAGE_H))
        self.page += 1
        self.y = _MARGIN

    def finish_page(self) -> None:
        if self.fig is None:
            return
        self.fig.text(_MARGIN / _PAGE_W, 0.4 / _PAGE_H, self.footer, fontsize=7.5, color=_MUTED)
        self.fig.text(
            1 - _MARGIN / _PAGE_W, 0.4 / _PAGE_H, f"page {self.page}", fontsize=7.5, color=_MUTED, ha="right"
        )
        self.pdf.savefig(self.fig)
        self.fig = None

    def ensure(self, height_in: float) -> None:
        """Start a new page unless ``height_in`` inches still fit on this one."""
        if self.fig is None or self.y + height_in > _PAGE_H - _MARGIN:
            self.new_page()

    # -- blocks ----------------------------------------------------------------
    def _fy(self, y_in: float) -> float:
        return 1 - y_in / _PAGE_H

    def text(
        self,
        text: str,
        size: float = 9.5,
        color: str = _INK,
        weight: str = "normal",
        indent: float = 0.0,
        gap: float = 0.06,
        box: str | None = None,
    ) -> None:
        width = _USABLE_W - indent
        lines = textwrap.wrap(text, _chars_per_line(size, width)) or [""]
        lh = size * 1.38 / 72
        self.ensure(lh * min(len(lines), 3))
        for line in lines:
            self.ensure(lh)
            self.fig.text(
                (_MARGIN + indent) / _PAGE_W,
                self._fy(self.y + lh * 0.8),
                line,
                fontsize=size,
                color=color,
                weight=weight,
                bbox=None if box is None else dict(facecolor=box, edgecolor="none", pad=1.5),
            )
            self.y += lh
        self.y += gap

    def heading(self, text: str, size: float = 14) -> None:
        self.ensure(0.9)
        self.y += 0.12
        lh = size * 1.4 / 72
        self.fig.text(
            _MARGIN / _PAGE_W, self._fy(self.y + lh * 0.8), text, fontsize=size, weight="bold", color=_INK
        )
        self.y += lh + 0.04
        self.fig.add_artist(_hline(self._fy(self.y), _ACCENT, 1.4))
        self.y += 0.12

    def table(self, num: int, t: Table) -> None:
        size = 8.5
        rh = size * 1.6 / 72
        cols = len(t.columns)
        widths = [
            max(len(str(t.columns[j])), *(len(str(r[j])) for r in t.rows))
            if t.rows
            else len(str(t.columns[j]))
            for j in range(cols)
        ]
        total = sum(widths) or 1
        scale = min(1.0, _USABLE_W / (total * size * 0.55 / 72 + 0.25 * cols))
        col_w = [(w * size * 0.55 / 72 + 0.25) * scale for w in widths]
        self.text(f"Table {num}. {t.caption}", size=8.5, color=_MUTED, gap=0.02)
        self.ensure(rh * (min(len(t.rows), 4) + 1.5))
        numeric = t.numeric_columns()

        def row(cells: list[str], bold: bool, color: str) -> None:
            x = _MARGIN
            for j, c in enumerate(cells):
                right = numeric[j]
                xx = x + col_w[j] - 0.08 if right else x
                self.fig.text(
                    xx / _PAGE_W,
                    self._fy(self.y + rh * 0.72),
                    str(c),
                    fontsize=size * scale,
                    weight="bold" if bold else "normal",
                    color=color,
                    ha="right" if right else "left",
                )
                x += col_w[j]
            self.y += rh

        x_end = (_MARGIN + sum(col_w)) / _PAGE_W
        row(t.columns, True, _INK)
        self.fig.add_artist(_hline(self._fy(self.y), _INK, 1.0, x_end))
        for i, r in enumerate(t.rows):
            self.ensure(rh)
            flag = t.flags[i] if i < len(t.flags) else ""
            row(r, flag == "bad", {"bad": "#a8321f", "good": "#25704a"}.get(flag, _INK))
            self.fig.add_artist(_hline(self._fy(self.y), "#d8dde5", 0.5, x_end))
        self.y += 0.15

    def figure(self, num: int, f: FigureItem) -> None:
        import matplotlib.image as mpimg

        img = mpimg.imread(io.BytesIO(f.png), format="png")
        w, h = _figure_size(f)
        caption = f"Figure {num}. {f.title}. {f.caption}"
        cap_lines = len(textwrap.wrap(caption, _chars_per_line(8.5)))
        self.ensure(h + cap_lines * 8.5 * 1.38 / 72 + 0.2)
        x0 = _MARGIN + (_USABLE_W - w) / 2
        ax = self.fig.add_axes([x0 / _PAGE_W, self._fy(self.y + h), w / _PAGE_W, h / _PAGE_H])
        ax.imshow(img, interpolation="lanczos")
        ax.set_axis_off()
        self.y += h + 0.08
        self.text(caption, size=8.5, color=_MUTED, gap=0.18)


def _figure_size(f: FigureItem) -> tuple[float, float]:
    """Width and height (inches) a figure takes on the page."""
    w = _USABLE_W if f.wide else min(_USABLE_W, f.width / 130 * 0.95)
    h = w * f.height / f.width
    max_h = _PAGE_H - 2 * _MARGIN - 1.2
    if h > max_h:
        h = max_h
        w = h * f.width / f.height
    return w, h


def _text_height(text: str, size: float) -> float:
    return len(textwrap.wrap(text, _chars_per_line(size)) or [""]) * size * 1.38 / 72 + 0.06


def _section_start_height(s: Section) -> float:
    """Room for the heading, the paragraphs and the first block, so a heading is never orphaned."""
    need = 0.9 + sum(_text_height(p, 9.5) for p in s.paragraphs)
    first = s.blocks[0] if s.blocks else None
    if isinstance(first, FigureItem):
        need += _figure_size(first)[1] + 0.6
    elif isinstance(first, Table):
        need += (len(first.rows) + 2) * 8.5 * 1.6 / 72
    elif isinstance(first, Note):
        need += _text_height(first.text, 8.5)
    return min(need, _PAGE_H - 2 * _MARGIN - 0.5)


def _hline(y: float, color: str, lw: float, x_end: float | None = None):
    from matplotlib.lines import Line2D

    x1 = x_end if x_end is not None else 1 - _MARGIN / _PAGE_W
    return Line2D([_MARGIN / _PAGE_W, x1], [y, y], color=color, lw=lw)


def _section(flow: _Flow, i: int, s: Section, counters: dict[str, int]) -> None:
    flow.heading(f"{i}  {s.title}")
    for p in s.paragraphs:
        flow.text(p)
    for b in s.blocks:
        if isinstance(b, Note):
            flow.text(
                ("Note: " if s.status != "skipped" else "") + b.text,
                size=8.5,
                color="#8a5a00",
                box="#fff6e0" if s.status != "skipped" else "#f0f2f5",
                gap=0.1,
            )
        elif isinstance(b, Table):
            counters["table"] += 1
            flow.table(counters["table"], b)
        else:
            counters["figure"] += 1
            flow.figure(counters["figure"], b)


def write_pdf(report: Report, path: str | Path) -> Path:
    """Write the report to ``path`` as a PDF (A4 pages; the caller handles atomic renames).

    Parameters
    ----------
    report : Report
        The built report.
    path : str or pathlib.Path
        Output file.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    # PdfPages draws every page with the PDF backend whatever the current backend is: no
    # matplotlib.use() here, so a notebook that writes a report keeps its inline plots.
    from matplotlib.backends.backend_pdf import PdfPages

    path = Path(path)
    with PdfPages(
        path,
        metadata={
            "Title": f"{report.title} - {report.subtitle}",
            "Creator": "crawlergrip",
            "CreationDate": None,
        },
    ) as pdf:
        flow = _Flow(pdf, footer=f"{report.title} - {report.subtitle}")
        flow.new_page()
        flow.y = 1.4
        flow.text(report.title, size=22, weight="bold", gap=0.05)
        flow.text(report.subtitle, size=13, color=_MUTED, gap=0.3)
        for k, v in report.facts:
            flow.text(f"{k}: {v}", size=9, color=_MUTED, gap=0.0)
        flow.y += 0.35
        flow.text("Contents", size=12, weight="bold", gap=0.08)
        for i, s in enumerate(report.sections, 1):
            tag = "" if s.status == "ok" else f"  [{s.status}]"
            flow.text(f"{i}. {s.title}{tag}", size=10, indent=0.2, gap=0.0)
        counters = {"table": 0, "figure": 0}
        flow.new_page()
        for i, s in enumerate(report.sections, 1):
            # Sections flow on; one starts a new page when its start would not fit.
            flow.ensure(_section_start_height(s))
            _section(flow, i, s, counters)
        flow.finish_page()
    return path
