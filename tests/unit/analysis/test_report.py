"""Tests of the design report: self-contained HTML, PDF, graceful degradation, atomic writes."""

from __future__ import annotations

import base64
import math
import re
import struct
import zlib

import numpy as np
import pytest

from analysis.report import REPORT_STEM, SECTIONS, build_report
from analysis.report import sections as S
from analysis.report.document import Report, Section
from analysis.report.html import render_html
from analysis.report.pdf import write_pdf
from analysis.report.sections import SUMMARY
from analysis.report.sections.study import _redact
from tendon_model import ArgumentError, GripperDesign

# Every figure the full report of a design must carry (without a study), by key.
EXPECTED_FIGURES = (
    "moment-arms",
    "mode-curve",
    "closing-path",
    "grasp-force",
    "state-map",
    "crawler-band",
    "elasticities",
    "sobol",
    "lift-heights",
)


def _tiny_png(w: int = 4, h: int = 3, value: int = 90) -> bytes:
    """A valid grey PNG built by hand (no matplotlib), w x h pixels."""
    raw = b"".join(b"\x00" + bytes([value]) * w for _ in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    body = chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    return b"\x89PNG\r\n\x1a\n" + body


def _toy_report() -> Report:
    a = Section("alpha", "Alpha <section>")
    a.paragraphs.append("Text with <b>markup</b> & ampersand.")
    a.add_table("t", "a table", ["name", "value (mm)"], [["l_D", "74"], ["l_P", "92"]], ["", "bad"])
    a.add_figure("f1", "A figure", "What to read.", _tiny_png())
    b = Section("beta", "Beta")
    with b.attempt("the missing part"):
        raise ImportError("no module named 'nowhere'")
    c = Section("gamma", "Gamma", status="skipped")
    c.note("Nothing to show.")
    return Report("Title", "Sub", facts=[("seed", "0")], sections=[a, b, c])


def _assert_self_contained(html: str) -> None:
    assert not re.search(r"https?://", html), "the report must not reference any URL"
    assert "<link" not in html and "@import" not in html and "url(" not in html
    assert "<script" not in html
    for src in re.findall(r'src="([^"]*)"', html):
        assert src.startswith("data:image/png;base64,"), src[:60]
    for href in re.findall(r'href="([^"]*)"', html):
        assert href.startswith("#"), href


# --------------------------------------------------------------------------------------
# writers on a hand-made report (fast, no model)


def test_html_escapes_text_and_embeds_figures_as_data_uris():
    html = render_html(_toy_report())
    _assert_self_contained(html)
    assert "Alpha &lt;section&gt;" in html and "&lt;b&gt;markup&lt;/b&gt; &amp; ampersand" in html
    src = re.search(r'src="data:image/png;base64,([^"]+)"', html).group(1)
    assert base64.b64decode(src) == _tiny_png()
    assert '<tr class="bad">' in html


def test_degraded_part_shows_a_visible_note_and_status():
    rep = _toy_report()
    beta = rep.sections[1]
    assert beta.status == "degraded"
    assert "the missing part" in beta.notes[0] and "not available" in beta.notes[0]
    html = render_html(rep)
    block = html[html.index('id="sec-beta"') : html.index('id="sec-gamma"')]
    assert 'data-status="degraded"' in block and 'class="note"' in block and "the missing part" in block
    assert "badge degraded" in html and "badge skipped" in html


def test_attempt_does_not_swallow_keyboard_interrupt():
    sec = Section("x", "X")
    with pytest.raises(KeyboardInterrupt):
        with sec.attempt("part"):
            raise KeyboardInterrupt
    assert sec.status == "ok"


@pytest.mark.slow  # over 10 s
def test_pdf_has_a_title_page_and_flows_sections(tmp_path):
    path = write_pdf(_toy_report(), tmp_path / "r.pdf")
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and data.rstrip().endswith(b"%%EOF")
    assert len(re.findall(rb"/Type\s*/Page[^s]", data)) == 2  # title page + the three short sections
    long = _toy_report()
    long.sections[0].paragraphs.extend(["word " * 200] * 12)
    data = write_pdf(long, tmp_path / "long.pdf").read_bytes()
    assert len(re.findall(rb"/Type\s*/Page[^s]", data)) >= 3  # a long section breaks onto more pages


# --------------------------------------------------------------------------------------
# input validation


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(trials=0), "trials"),
        (dict(seed=-1), "seed"),
        (dict(study="s"), "storage"),
        (dict(workers=0), "workers"),
    ],
)
def test_bad_arguments_name_the_field(tmp_path, kw, field):
    with pytest.raises(ArgumentError, match=field):
        build_report(GripperDesign.paper_optimum(), tmp_path, **kw)


def test_design_must_be_a_gripper_design(tmp_path):
    with pytest.raises(TypeError, match="design"):
        build_report({"l_D": 0.07}, tmp_path)


# --------------------------------------------------------------------------------------
# atomic writes


def test_failed_build_leaves_previous_report_untouched(tmp_path, monkeypatch):
    import analysis.report as R

    (tmp_path / f"{REPORT_STEM}.html").write_text("old html")
    (tmp_path / f"{REPORT_STEM}.pdf").write_text("old pdf")
    monkeypatch.setattr(S, "SECTIONS", (("parameters", "Design parameters", S.build_parameters),))

    def broken_pdf(report, path):
        path.write_bytes(b"%PDF half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(R, "write_pdf", broken_pdf)
    with pytest.raises(RuntimeError, match="disk full"):
        build_report(GripperDesign.paper_optimum(), tmp_path, workers=1)
    assert (tmp_path / f"{REPORT_STEM}.html").read_text() == "old html"
    assert (tmp_path / f"{REPORT_STEM}.pdf").read_text() == "old pdf"
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{REPORT_STEM}.html", f"{REPORT_STEM}.pdf"]


# --------------------------------------------------------------------------------------
# sections against physics


def test_parameter_table_flags_a_design_outside_the_paper_box():
    d = GripperDesign.paper_optimum(l_D=0.090)  # Table I: l_D <= 80 mm
    ctx = S.ReportContext(design=d, label="long DP")
    sec = Section("parameters", "p")
    S.build_parameters(ctx, sec)
    table = sec.tables[0]
    row = next(r for r in table.rows if r[0] == "l_D")
    i = table.rows.index(row)
    assert row[2] == "90" and row[-1].startswith("NO") and table.flags[i] == "bad"
    assert all(f == "" for j, f in enumerate(table.flags) if j != i)
    assert any("l_D" in n for n in sec.notes)


def test_moment_arms_match_the_routing_geometry():
    # The SPEC's closed forms (paper eq. 1): direct run R*sqrt(1+sin theta), pulley r; r_M = R_M - delta.
    d = GripperDesign.paper_optimum()
    ctx = S.ReportContext(design=d, label="paper")
    sec = Section("transmission", "t")
    S.build_transmission(ctx, sec)
    assert sec.status == "ok", sec.notes
    th = np.linspace(0.0, d.theta_ofs, 121)
    arms = ctx.cache["moment_arms"]
    direct_M, direct_I = d.R_M * np.sqrt(1 + np.sin(th)), d.R_I * np.sqrt(1 + np.sin(th))
    np.testing.assert_allclose(arms["MP: finger 1 (direct + pulley)"], direct_M + d.r_M, rtol=1e-12)
    np.testing.assert_allclose(arms["IP: finger 1 (direct - pulley)"], direct_I - d.r_I, rtol=1e-12)
    np.testing.assert_allclose(arms["MP: finger 2, motor side"], direct_M, rtol=1e-12)
    np.testing.assert_allclose(arms["MP: finger 2, slider side"], d.r_M, rtol=1e-12)
    np.testing.assert_allclose(arms["IP: finger 2, slider side"], -d.r_I, rtol=1e-12)
    assert [f.key for f in sec.figures] == ["moment-arms"]


@pytest.mark.slow  # over 10 s
def test_mode_switch_tensions_in_the_text_follow_the_slider_spring():
    # Unloaded crawler: switches at T_pt and T_pt + k_s*x_max (SPEC, "Modes").
    d = GripperDesign.paper_optimum(T_pt=10.0, k_s=2000.0, x_max=0.015)
    ctx = S.ReportContext(design=d, label="x")
    sec = Section("modes", "m")
    S.build_modes(ctx, sec)
    text = sec.paragraphs[0]
    assert "T_pt = 10.0 N" in text and f"= {10.0 + 2000.0 * 0.015:.1f} N" in text
    d2 = GripperDesign.paper_optimum(T_pt=50.0, k_s=5000.0, x_max=0.020)  # 150 N > T_max
    sec2 = Section("modes", "m")
    S.build_modes(S.ReportContext(design=d2, label="y"), sec2)
    assert any("never reaches its end" in n for n in sec2.notes)


def test_study_section_is_skipped_without_a_study():
    sec = Section("study", "s")
    S.build_study(S.ReportContext(design=GripperDesign.paper_optimum(), label="p"), sec)
    assert sec.status == "skipped" and sec.notes


@pytest.mark.slow
def test_study_section_reads_the_study_record(tmp_path):
    from analysis.study import optimize

    url = f"sqlite:///{tmp_path / 'st.db'}"
    optimize("demo", url, n_trials=8, objective="analytic", seed=0, prune_infeasible=False)
    ctx = S.ReportContext(design=GripperDesign.paper_optimum(), label="p", study="demo", storage=url)
    sec = Section("study", "s")
    S.build_study(ctx, sec)
    assert sec.status == "ok", sec.notes
    keys = [f.key for f in sec.figures]
    assert keys[0] == "history" and "effects" in keys
    counts = dict(sec.tables[0].rows)
    assert counts["trials"] == "8" and counts["complete"] == "8"
    # The best value in the table is the best over the study's trials, read independently here.
    import optuna

    best = optuna.load_study(study_name="demo", storage=url).best_value
    assert ctx.cache["study_best"] == pytest.approx(best)


def test_missing_study_is_a_visible_note_not_a_crash(tmp_path):
    ctx = S.ReportContext(
        design=GripperDesign.paper_optimum(),
        label="p",
        study="nope",
        storage=f"sqlite:///{tmp_path / 'none.db'}",
    )
    sec = Section("study", "s")
    S.build_study(ctx, sec)
    assert sec.status == "degraded" and "study record" in sec.notes[0]


# --------------------------------------------------------------------------------------
# the whole report


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return build_report(GripperDesign.paper_optimum(), out, quick=True, label="paper", workers=1)


@pytest.mark.slow
def test_quick_report_has_every_section_and_figure(quick_report):
    html = quick_report.html.read_text(encoding="utf-8")
    _assert_self_contained(html)
    for key, _title, _fn in (SUMMARY, *SECTIONS):
        assert f'id="sec-{key}"' in html, key
    degraded = {k: quick_report.notes.get(k) for k, s in quick_report.sections.items() if s == "degraded"}
    assert not degraded, degraded
    for key in EXPECTED_FIGURES:
        assert f'id="fig-{key}"' in html, key
    from planar_sim import PAPER_OBJECTS

    strips = re.findall(r'id="fig-filmstrip-[^"]+"', html)
    assert len(strips) == len(PAPER_OBJECTS)
    n_img = html.count('src="data:image/png;base64,')
    assert n_img == len(EXPECTED_FIGURES) + len(PAPER_OBJECTS)
    assert html.count("<figcaption>") == n_img
    assert quick_report.pdf.read_bytes().startswith(b"%PDF")
    assert math.isfinite(quick_report.seconds)


# --------------------------------------------------------------------------------------
# command line


def test_cli_bad_design_is_one_line_and_exit_2(tmp_path, capsys):
    from analysis.cli import main

    code = main(["report", "--design", "no_such_design", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no_such_design" in err[0]
    assert not (tmp_path / "r").exists()


def test_cli_bad_trials_names_the_field(tmp_path, capsys):
    from analysis.cli import main

    code = main(["report", "--design", "paper", "--out", str(tmp_path), "--trials", "0"])
    assert code == 2 and "trials" in capsys.readouterr().err


def test_cli_best_design_needs_a_study(tmp_path, capsys):
    from analysis.cli import main

    code = main(["report", "--design", "best", "--out", str(tmp_path)])
    assert code == 2 and "--study" in capsys.readouterr().err


def test_storage_password_is_never_shown():
    assert (
        _redact("postgresql://crawler:s3cret@db.example.org:5432/studies")
        == "postgresql://***@db.example.org:5432/studies"
    )
    assert _redact("sqlite:///studies.db") == "sqlite:///studies.db"


def test_same_design_same_figure_bytes():
    # Same inputs, same output: the rendered PNG carries no timestamp or random state.
    d = GripperDesign.paper_optimum()
    pngs = []
    for _ in range(2):
        sec = Section("transmission", "t")
        S.build_transmission(S.ReportContext(design=d, label="p"), sec)
        pngs.append(sec.figures[0].png)
    assert pngs[0] == pngs[1]


@pytest.mark.slow
def test_box_reach_table_follows_the_statics():
    # Reference: tendon_model.statics.box_reach. Table I's design reaches none of the boxes; a 40 mm DP
    # brings the 150x30 box within the crawler's travel (needs 9 mm of 15), and the table says so.
    from tendon_model.statics import box_reach

    for d, want in (
        (GripperDesign.paper_optimum(), [False] * 4),
        (GripperDesign.paper_optimum(l_D=0.04), None),
    ):
        ctx = S.ReportContext(design=d, label="x")
        sec = Section("ejection", "e")
        S.build_ejection(ctx, sec)
        table = next(t for t in sec.tables if t.key == "box-reach")
        reach = box_reach(d)
        assert len(table.rows) == 4
        col = table.columns.index("reachable")
        assert [r[col] == "yes" for r in table.rows] == list(reach.reachable)
        assert table.flags == ["good" if ok else "bad" for ok in reach.reachable]
        assert [r[1] for r in table.rows] == [f"{1e3 * v:.0f}" for v in reach.rise_needed]
        if want is not None:
            assert list(reach.reachable) == want
    assert box_reach(GripperDesign.paper_optimum(l_D=0.04)).reachable[3]


# --------------------------------------------------------------------------------------
# PDF: sharp figures, headings kept with their figures (issue 14)


def _grey_png(w: int, h: int) -> bytes:
    return _tiny_png(w, h, value=120)


def test_pdf_embeds_figures_at_their_own_resolution(tmp_path):
    # A 1300 x 500 px figure: shown 6.5 in wide, it is 200 dpi on paper, and the PDF must carry those
    # pixels, not a copy resampled to the page's 72 dpi (which blurs when zoomed).
    sec = Section("f", "F")
    sec.add_figure("big", "Big", "A wide figure.", _grey_png(1300, 500), wide=True)
    data = write_pdf(Report("T", "S", sections=[sec]), tmp_path / "r.pdf").read_bytes()
    widths = [int(w) for w in re.findall(rb"/Width (\d+)", data)]
    assert widths == [1300], widths


@pytest.mark.slow  # over 10 s
def test_pdf_keeps_each_heading_on_the_page_of_its_first_figure(tmp_path):
    caption = "What to read from it, at some length. " * 14  # a caption of several lines
    for filler in range(0, 40, 3):
        first = Section("a", "A")
        first.paragraphs.extend(["Filler text for the page. " * 12] * filler)
        first.add_table("t", "t", ["a", "b"], [["1", "2"]])
        second = Section("b", "B")
        second.paragraphs.append("The section's one paragraph.")
        second.add_figure("fig", "Figure", caption, _grey_png(1300, 700), wide=True)
        placed: list = []
        write_pdf(Report("T", "S", sections=[first, second]), tmp_path / "r.pdf", placed=placed)
        heading = next(p for k, key, p in placed if k == "heading" and key.endswith("B"))
        figure = next(p for k, key, p in placed if k == "figure" and key == "fig")
        assert heading == figure, (filler, placed)


def test_pdf_text_and_wide_tables_stay_inside_the_margins_at_a_readable_size():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from analysis.report import pdf as P
    from analysis.report.document import Table

    pages = []

    class Sink:
        def savefig(self, fig):
            pages.append(fig)

    flow = P._Flow(Sink(), footer="")
    flow.new_page()
    flow.text(
        "Key numbers of design 'paper', gathered from the sections below. Green rows meet the reference "
        "given, red rows do not. The ejection map (section 'Grasp states') finds 100 % of finger 1's "
        "quasi-static enveloping grasps holding. It covers PP + DP contacts on straight faces."
    )
    reference = "straight faces only, not tip pinches; cyl:20 ejected between the tips in the simulation"
    flow.table(
        1, Table("s", "Summary.", ["quantity", "this design", "reference"], [["q" * 50, "1", reference]])
    )
    flow.finish_page()
    fig = pages[0]
    FigureCanvasAgg(fig).draw()
    r = fig.canvas.get_renderer()
    right = (1 - P._MARGIN / P._PAGE_W) * fig.bbox.width
    texts = [t for t in fig.texts if t.get_text().strip() and not t.get_text().startswith("page")]
    assert max(t.get_window_extent(r).x1 for t in texts) <= right + 1, "a line runs past the right margin"
    assert min(t.get_fontsize() for t in texts) >= 8.0  # a long cell wraps instead of shrinking the table
