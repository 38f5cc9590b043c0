"""Pictures of a trial: a filmstrip of frames and an animation (the only matplotlib importer).

Frames are drawn from a result's traces (joint angles, palm height, object
pose; see :data:`~planar_sim.result.TRACE_FIELDS`) with the hand geometry of
:func:`tendon_model.kinematics.finger_points`, like the paper's simulation
figure: hand, object, ground, and a thin line from finger 2's tip along its
inner face whose length is the slider travel so far (the belt's draw since the slider
started to yield; the belt also moves in mode (a) as the fingers close).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripError
from tendon_model.kinematics import finger_points

from .objects import ObjectSpec

__all__ = ["filmstrip", "animate", "draw_frame"]

_HAND = "#4a6fa5"
_BELT = "#d1495b"
_OBJ = "#edae49"
_MODE_TEXT = {"a": "(a) slider at rest", "b": "(b) crawler pulls", "c": "(c) slider at end"}


def _capsule(a: np.ndarray, b: np.ndarray, r: float, n: int = 10) -> np.ndarray:
    d = b - a
    ang = math.atan2(d[1], d[0])
    pts = [
        b + r * np.array([math.cos(ang + t), math.sin(ang + t)])
        for t in np.linspace(-math.pi / 2, math.pi / 2, n)
    ]
    pts += [
        a + r * np.array([math.cos(ang + t), math.sin(ang + t)])
        for t in np.linspace(math.pi / 2, 3 * math.pi / 2, n)
    ]
    return np.array(pts)


def _need_traces(result: Any) -> dict:
    if result.traces is None or len(result.traces.get("t", [])) == 0:
        raise CrawlergripError("this result has no traces: run the trial with trace=True")
    return result.traces


def draw_frame(
    ax: Any,
    result: Any,
    i: int,
    design: GripperDesign,
    obj: ObjectSpec,
    xlim: tuple[float, float],
    ylim: tuple[float, float],
) -> None:
    """Draw trace sample ``i`` of ``result`` on ``ax`` (axes in mm)."""
    tr = result.traces
    q = np.array(
        [tr["theta_M1"][i], tr["theta_I1"][i], tr["theta_M2"][i], tr["theta_I2"][i], tr["theta_c"][i]]
    )
    y_palm = float(tr["y_palm"][i])
    fp = finger_points(design, q, y_palm)
    t = design.link_thickness * 1e3
    mm = lambda p: np.asarray(p, dtype=float) * 1e3  # noqa: E731
    ax.axhspan(ylim[0], 0.0, color="0.85", zorder=0)
    ax.plot(xlim, [0, 0], color="0.4", lw=0.8, zorder=1)
    ax.add_patch(
        Polygon(_capsule(mm(fp.mp2), mm(fp.mp1), t / 2), closed=True, fc=_HAND, ec="k", lw=0.6, zorder=3)
    )
    for mp, ip, tc in ((fp.mp1, fp.ip1, fp.tip_centre1), (fp.mp2, fp.ip2, fp.tip_centre2)):
        ax.add_patch(
            Polygon(_capsule(mm(mp), mm(ip), t / 2), closed=True, fc=_HAND, ec="k", lw=0.6, zorder=3)
        )
        ax.add_patch(
            Polygon(_capsule(mm(ip), mm(tc), t / 2), closed=True, fc=_HAND, ec="k", lw=0.6, zorder=3)
        )
    # The crawler: belt along finger 2's inner face, and the travel line.
    ip2, tc2 = mm(fp.ip2), mm(fp.tip_centre2)
    u = (tc2 - ip2) / max(np.linalg.norm(tc2 - ip2), 1e-9)
    n = np.array([-u[1], u[0]])
    ax.plot(
        *np.array([ip2 + n * t / 2, tc2 + n * t / 2]).T, color=_BELT, lw=2.5, zorder=4, solid_capstyle="round"
    )
    arc = np.array(
        [
            tc2 + (design.tip_radius * 1e3) * np.array([math.cos(a), math.sin(a)])
            for a in np.linspace(math.atan2(n[1], n[0]) - math.pi, math.atan2(n[1], n[0]), 20)
        ]
    )
    ax.plot(*arc.T, color=_BELT, lw=2.5, zorder=4)
    travel = float(tr["x_s"][i]) * 1e3
    tip = tc2 + n * t / 2
    ax.plot(*np.array([tip + n * 3, tip + n * 3 - u * travel]).T, color="k", lw=0.8, zorder=5)
    # The object.
    c, s = math.cos(tr["obj_angle"][i]), math.sin(tr["obj_angle"][i])
    R = np.array([[c, -s], [s, c]])
    pts = (np.array(obj.outline()) @ R.T + np.array([tr["obj_x"][i], tr["obj_y"][i]])) * 1e3
    ax.add_patch(Polygon(pts, closed=True, fc=_OBJ, ec="k", lw=0.6, zorder=2))
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    mode = str(tr["mode"][i])
    ax.set_title(
        f"t = {tr['t'][i]:.2f} s, T = {tr['T_m'][i]:.0f} N\n{_MODE_TEXT.get(mode, mode)}", fontsize=8
    )


def _window(result: Any, design: GripperDesign, i: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """A fixed-size view (mm) that follows the palm up during the lift."""
    reach = (design.l_M / 2 + design.l_P + design.l_D) * 1e3
    height = (1.5 * design.l_P + design.l_D) * 1e3 + 60.0
    y_palm = float(result.traces["y_palm"][i]) * 1e3
    bottom = max(-15.0, y_palm - (design.l_P + design.l_D) * 1e3 - 40.0)
    return (-reach, reach), (bottom, bottom + height)


def filmstrip(
    result: Any, path: str | Path, n_frames: int = 6, times: list[float] | None = None, dpi: int = 130
) -> Path:
    """Draw a row of frames of a trial and save it.

    Parameters
    ----------
    result : TrialResult
        A result recorded with ``trace=True``.
    path : str or Path
        Output image (any matplotlib format: .png, .pdf, .svg).
    n_frames : int
        Number of frames, evenly spaced over the closing and the first part of
        the lift (or at ``times``).
    times : list of float, optional
        Times of the frames, s.
    dpi : int
        Resolution of raster output.

    Returns
    -------
    Path
        The file written.
    """
    tr = _need_traces(result)
    design = GripperDesign.from_dict(result.design)
    obj = ObjectSpec.from_dict(result.object)
    t = np.asarray(tr["t"])
    if times is None:
        t_end = min(float(t[-1]), result.closing_time + 0.6) if result.closing_time > 0 else float(t[-1])
        times = list(np.linspace(float(t[0]), t_end, n_frames))
    idx = [int(np.argmin(np.abs(t - tt))) for tt in times]
    xlim, ylim = _window(result, design, idx[0])
    w = (xlim[1] - xlim[0]) / (ylim[1] - ylim[0])
    # A bare Figure, not pyplot: drawing a filmstrip neither opens a window nor switches the
    # caller's backend (a notebook keeps its inline plots).
    fig = Figure(figsize=(2.4 * len(idx) * w, 2.4 + 0.6))
    axes = np.atleast_1d(fig.subplots(1, len(idx)))
    for ax, i in zip(axes, idx, strict=False):
        draw_frame(ax, result, i, design, obj, *_window(result, design, i))
    fig.suptitle(
        f"{result.object.get('spec', '')}: {result.outcome}, lift {result.lift_height * 1e3:.0f} mm "
        f"(seed {result.seed}); red: crawler, line: crawler travel",
        fontsize=9,
    )
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def animate(result: Any, path: str | Path, fps: int = 25, max_frames: int = 200, dpi: int = 90) -> Path:
    """Write an animation of a trial: GIF (Pillow), or MP4 when ``path`` ends in .mp4 and ffmpeg exists.

    Parameters
    ----------
    result : TrialResult
        A result recorded with ``trace=True``.
    path : str or Path
        Output file (.gif or .mp4).
    fps : int
        Frames per second.
    max_frames : int
        At most this many frames (trace samples are thinned evenly).
    dpi : int
        Resolution.

    Returns
    -------
    Path
        The file written (a .gif when MP4 was asked for but ffmpeg is missing).
    """
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    tr = _need_traces(result)
    design = GripperDesign.from_dict(result.design)
    obj = ObjectSpec.from_dict(result.object)
    n = len(tr["t"])
    idx = sorted(set(np.linspace(0, n - 1, min(n, max_frames)).astype(int).tolist()))
    fig = Figure(figsize=(4, 4))
    ax = fig.subplots()

    def update(k: int) -> list:
        ax.clear()
        draw_frame(ax, result, idx[k], design, obj, *_window(result, design, idx[k]))
        return []

    anim = FuncAnimation(fig, update, frames=len(idx), blit=False)
    path = Path(path)
    if path.suffix == ".mp4" and shutil.which("ffmpeg"):
        anim.save(path, writer=FFMpegWriter(fps=fps), dpi=dpi)
    else:
        if path.suffix != ".gif":
            path = path.with_suffix(".gif")
        anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    return path
