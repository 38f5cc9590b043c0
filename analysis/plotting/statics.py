"""Figures of the quasi-static model: moment arms, slider modes, closing path and grasp force.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._style import (
    COLORS,
    bare_figure,
    bare_subplots,
    house_style,
    shade_modes,
)


def moment_arms_figure(
    theta: np.ndarray, arms: Mapping[str, np.ndarray], paper_arms: Mapping[str, float] | None = None
):
    """Moment arms of the tendon runs against joint flexion.

    Parameters
    ----------
    theta : array_like, shape (n,)
        Joint flexion, rad (plotted in degrees).
    arms : mapping of str to array_like, shape (n,)
        Label -> moment arm, m (plotted in mm). Labels starting with ``"MP"``
        go to the left panel, ``"IP"`` to the right.
    paper_arms : mapping of str to float, optional
        Label -> constant reference value, m, drawn dashed.
    """
    deg = np.degrees(np.asarray(theta, dtype=float))
    with house_style():
        fig, axes = bare_subplots(1, 2, figsize=(9.0, 4.2), sharex=True)
        styles = {"1": ("-", COLORS["finger1"]), "2": ("-", COLORS["finger2"]), "s": ("--", COLORS["slider"])}
        for ax, joint in zip(axes, ("MP", "IP"), strict=True):
            for label, a in arms.items():
                if not label.startswith(joint):
                    continue
                key = "s" if "slider" in label else ("2" if "finger 2" in label else "1")
                ls, c = styles[key]
                ax.plot(
                    deg,
                    1e3 * np.asarray(a, dtype=float),
                    ls=ls,
                    color=c,
                    label=label[len(joint) :].strip(" :"),
                )
            for label, v in (paper_arms or {}).items():
                if label.startswith(joint):
                    ax.axhline(
                        1e3 * v, color=COLORS["ref"], ls=":", lw=1.2, label=label[len(joint) :].strip(" :")
                    )
            ax.set_title(f"{joint} joint")
            ax.set_xlabel(f"flexion theta_{joint[0]} (deg)")
            ax.set_ylabel("moment arm (mm)")
            ax.axhline(0, color="#59616d", lw=0.8)
            # Below the axes: inside, a legend always sits on one of these curves.
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=1)
        fig.tight_layout()
    return fig


def mode_curve_figure(
    T: np.ndarray,
    torques: Mapping[str, np.ndarray],
    x_s: np.ndarray,
    T_s: np.ndarray,
    modes: Sequence[str],
    switches: Sequence[float] = (),
    T_max: float | None = None,
):
    """Joint torques, slider position and slider tension against motor tension, mode bands shaded.

    Parameters
    ----------
    T : array_like, shape (n,)
        Motor-side tendon tension, N.
    torques : mapping of str to array_like, shape (n,)
        Label -> joint torque, N m (plotted in N mm).
    x_s : array_like, shape (n,)
        Slider position, m (plotted in mm).
    T_s : array_like, shape (n,)
        Slider-side tension, N.
    modes : sequence of str, shape (n,)
        Slider mode at each tension.
    switches : sequence of float
        Tensions of the mode switches, N (vertical lines).
    T_max : float, optional
        The motor's maximum tension, N.
    """
    T = np.asarray(T, dtype=float)
    with house_style():
        fig, grid = bare_subplots(2, 2, figsize=(9.5, 6.8))
        axes = grid.ravel()
        for ax, joint in zip(axes[:2], ("MP", "IP"), strict=True):
            for label, tau in torques.items():
                if joint not in label:
                    continue
                two = "2" in label
                ax.plot(
                    T,
                    1e3 * np.asarray(tau, dtype=float),
                    color=COLORS["finger2" if two else "finger1"],
                    ls="--" if two else "-",
                    lw=1.5 if two else 2.6,
                    label=label,
                )
            ax.set_ylabel("actuation torque (N mm)")
            ax.set_title(f"{joint} joint torques")
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2)
        axes[2].plot(T, 1e3 * np.asarray(x_s, dtype=float), color=COLORS["slider"])
        axes[2].set_ylabel("slider position x_s (mm)")
        axes[2].set_title("slider position")
        axes[3].plot(T, np.asarray(T_s, dtype=float), color=COLORS["slider"], lw=2.6, label="slider side T_s")
        axes[3].plot(T, T, color=COLORS["ink"], ls=":", lw=1.4, label="motor side T_m")
        axes[3].set_ylabel("tension (N)")
        axes[3].set_title("tendon tension")
        axes[3].legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2)
        for a in axes:
            shade_modes(a, T, modes)
            for s in switches:
                a.axvline(s, color="#59616d", lw=0.8, ls="--")
            a.set_xlabel("motor tension T_m (N)")
            if T_max is not None:
                a.set_xlim(T[0], T_max)
        fig.tight_layout()
    return fig


def closing_path_figure(
    poses: Sequence[Mapping[str, np.ndarray]],
    tip_paths: Mapping[str, np.ndarray],
    T: np.ndarray,
    aperture: np.ndarray,
    height: np.ndarray,
    pose_labels: Sequence[str] = (),
    modes: Sequence[str] | None = None,
    palm_lift: np.ndarray | None = None,
):
    """The free closing path drawn on the finger geometry, with aperture and tip height against tension.

    Parameters
    ----------
    poses : sequence of mapping
        Snapshots; each maps ``"finger1"``/``"finger2"`` to an (k, 2) polyline of joint points, m.
    tip_paths : mapping of str to array_like, shape (n, 2)
        Fingertip path of each finger over the closing, m.
    T : array_like, shape (n,)
        Motor tension along the path, N.
    aperture, height : array_like, shape (n,)
        Aperture between the DP inner faces and fingertip height above the ground, m.
    pose_labels : sequence of str
        Legend label of each snapshot.
    modes : sequence of str, optional
        Slider mode along the path, to shade the right panels.
    palm_lift : array_like, shape (n,), optional
        Palm rise that keeps the lower tip clear, m (dashed on the right panel).
    """
    T = np.asarray(T, dtype=float)
    with house_style():
        fig = bare_figure(figsize=(10.5, 3.9))
        gs = fig.add_gridspec(1, 3, width_ratios=[1.35, 1, 1])
        ax = fig.add_subplot(gs[0])
        n = max(len(poses), 1)
        for i, pose in enumerate(poses):
            alpha = 0.25 + 0.75 * (i + 1) / n
            lab = pose_labels[i] if i < len(pose_labels) else None
            for name, pts in pose.items():
                pts = 1e3 * np.asarray(pts, dtype=float)
                ax.plot(
                    pts[:, 0],
                    pts[:, 1],
                    "-o",
                    ms=3,
                    color=COLORS[name],
                    alpha=alpha,
                    lw=2.2,
                    label=lab if name == "finger1" else None,
                )
        for name, path in tip_paths.items():
            p = 1e3 * np.asarray(path, dtype=float)
            ax.plot(p[:, 0], p[:, 1], ":", color=COLORS[name], lw=1.3)
        ax.axhline(0, color="#59616d", lw=1.0)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title("closing path (finger 2 = crawler, left)")
        if pose_labels:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=7.5, ncol=2)
        a1 = fig.add_subplot(gs[1])
        a1.plot(T, 1e3 * np.asarray(aperture, dtype=float), color=COLORS["ink"])
        a1.set_ylabel("aperture (mm)")
        a1.set_title("aperture")
        a2 = fig.add_subplot(gs[2])
        h = np.asarray(height, dtype=float)
        if h.ndim == 2:
            for j, name in enumerate(("finger1", "finger2")[: h.shape[1]]):
                a2.plot(T, 1e3 * h[:, j], color=COLORS[name], label=name.replace("finger", "finger "))
        else:
            a2.plot(T, 1e3 * h, color=COLORS["ink"])
        if palm_lift is not None:
            a2.plot(
                T, 1e3 * np.asarray(palm_lift, dtype=float), color=COLORS["ref"], ls="--", label="palm lift"
            )
        a2.legend(loc="best")
        a2.set_ylabel("height (mm)")
        a2.set_title("fingertip height and palm lift")
        for a in (a1, a2):
            a.set_xlabel("motor tension T_m (N)")
            if modes is not None:
                shade_modes(a, T, modes)
        fig.tight_layout()
    return fig


def grasp_force_figure(
    width: np.ndarray,
    forces: Mapping[str, np.ndarray],
    holds: np.ndarray | None,
    T: float,
    reference: float = 20.0,
):
    """Parallel grasp force against object width at one tension, with the paper's reference band.

    Parameters
    ----------
    width : array_like, shape (n,)
        Object width, m (plotted in mm).
    forces : mapping of str to array_like, shape (n,)
        Label -> normal force, N.
    holds : array_like of bool, shape (n,), optional
        Whether the parallel-link stopper holds (a parallel grasp exists); False spans are hatched.
    T : float
        The motor tension, N.
    reference : float
        The paper's measured lower bound, N ("flat, above 20 N").
    """
    w = 1e3 * np.asarray(width, dtype=float)
    with house_style():
        fig, ax = bare_subplots(figsize=(7.0, 4.2))
        ymax = max(
            [reference * 1.6]
            + [
                float(np.nanmax(np.asarray(f, dtype=float))) * 1.15
                for f in forces.values()
                if np.any(np.isfinite(f))
            ]
        )
        ax.axhspan(reference, ymax, color=COLORS["slider"], alpha=0.08, lw=0)
        ax.axhline(
            reference,
            color=COLORS["slider"],
            ls="--",
            lw=1.1,
            label=f"paper prototype: flat, above {reference:g} N",
        )
        for label, f in forces.items():
            c = (
                COLORS["finger1"]
                if "finger 1" in label
                else COLORS["finger2"]
                if "finger 2" in label
                else COLORS["ink"]
            )
            ls = "-" if ("free" in label or "force" == label) else ("--" if "finger" in label else "-.")
            ax.plot(w, np.asarray(f, dtype=float), color=c, ls=ls, lw=2.2 if ls == "-" else 1.5, label=label)
        if holds is not None:
            holds = np.asarray(holds, dtype=bool)
            step = (w[1] - w[0]) if len(w) > 1 else 1.0
            for i in np.flatnonzero(~holds):
                ax.axvspan(w[i] - step / 2, w[i] + step / 2, color="#c0664a", alpha=0.12, lw=0)
        ax.set_ylim(0, ymax)
        ax.set_xlabel("object width (mm)")
        ax.set_ylabel("grasp force (N)")
        ax.set_title(f"parallel grasp force at T_m = {T:g} N")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=8, ncol=2)
        fig.tight_layout()
    return fig


def mode_curve_of(design: Any, n: int = 201) -> tuple[Any, Any]:
    """The slider-mode figure of a design (:func:`mode_curve_figure`), computed from the model.

    Parameters
    ----------
    design : GripperDesign
        The design (SI).
    n : int
        Motor tensions from 0 to ``T_max``.

    Returns
    -------
    (matplotlib.figure.Figure, ModeCurve)
        The figure and the unloaded, free-crawler mode curve it shows
        (:func:`tendon_model.statics.modes.mode_curve`).
    """
    from tendon_model.compiled import actuation_from_tensions
    from tendon_model.statics.modes import mode_curve

    d = design
    res = mode_curve(d, np.linspace(0.0, d.T_max, n), crawler="free")
    T = np.asarray(res.T_m, dtype=float)
    tau = actuation_from_tensions(d, np.asarray(res.q, dtype=float), T, np.asarray(res.T_s, dtype=float))
    torques = {
        "MP finger 1": tau[:, 0],
        "IP finger 1": tau[:, 1],
        "MP finger 2": tau[:, 2],
        "IP finger 2": tau[:, 3],
    }
    Tb, Tc = float(res.T_switch_b), float(res.T_switch_c)
    fig = mode_curve_figure(
        T,
        torques,
        res.x_s,
        res.T_s,
        [str(m) for m in np.asarray(res.mode)],
        switches=[v for v in (Tb, Tc) if np.isfinite(v) and v <= d.T_max],
        T_max=d.T_max,
    )
    return fig, res


def closing_path_of(design: Any) -> tuple[Any, Any]:
    """The free-closing figure of a design (:func:`closing_path_figure`), computed from the model.

    The tension ramp is resolved finely up to 1.25 times the tension at which the
    DPs meet (or ``T_max``), where the posture changes, and coarsely beyond.

    Returns
    -------
    (matplotlib.figure.Figure, FreeClosing)
        The figure and the free-closing result it shows
        (:func:`tendon_model.statics.closing.free_closing`, palm held still).
    """
    from tendon_model.kinematics import finger_points, initial_pose, palm_height_for_tip_clearance
    from tendon_model.statics.closing import TIP_CLEARANCE, free_closing

    d = design
    coarse = free_closing(d, np.linspace(0.0, d.T_max, 51))
    met = np.flatnonzero(np.asarray(coarse.aperture) <= 1e-6)
    T_end = float(coarse.T_m[met[0]]) if met.size else d.T_max
    T_hi = min(d.T_max, 1.25 * T_end)
    T = np.unique(np.r_[np.linspace(0.0, T_hi, 121), np.linspace(T_hi, d.T_max, 11)])
    res = free_closing(d, T)
    q = np.asarray(res.q, dtype=float)
    y0 = float(palm_height_for_tip_clearance(d, initial_pose(d), TIP_CLEARANCE))
    pts = finger_points(d, q, y0)
    thM = q[:, 0]
    targets = np.linspace(0.0, thM.max(), 5)
    picks = sorted(set(int(np.flatnonzero(thM >= t - 1e-9)[0]) for t in targets))
    poses, labels = [], []
    for i in picks:
        poses.append(
            {
                "finger1": np.array([pts.mp1[i], pts.ip1[i], pts.tip1[i]]),
                "finger2": np.array([pts.mp2[i], pts.ip2[i], pts.tip2[i]]),
            }
        )
        labels.append(f"T_m = {T[i]:.1f} N, theta_M = {np.degrees(thM[i]):.0f} deg")
    tips = {"finger1": np.asarray(pts.tip1), "finger2": np.asarray(pts.tip2)}
    view = T <= T_hi
    fig = closing_path_figure(
        poses,
        tips,
        T[view],
        np.asarray(res.aperture)[view],
        np.asarray(res.fingertip_height)[view],
        labels,
        [str(m) for m in np.asarray(res.mode)[view]],
        palm_lift=np.asarray(res.palm_lift)[view],
    )
    return fig, res


def grasp_force_of(design: Any, n: int = 80) -> tuple[Any, np.ndarray, Any, Any]:
    """The parallel-grasp-force figure of a design (:func:`grasp_force_figure`), computed from the model.

    Parameters
    ----------
    design : GripperDesign
        The design (SI); forces at its ``T_max``.
    n : int
        Object widths from 4 mm to 2 mm below the open hand's aperture.

    Returns
    -------
    (matplotlib.figure.Figure, numpy.ndarray, ParallelGrasp, ParallelGrasp)
        The figure, the widths (m) and the free- and blocked-crawler results
        (:func:`tendon_model.statics.grasp.parallel_grasp`).
    """
    from tendon_model.kinematics import aperture, initial_pose
    from tendon_model.statics.grasp import parallel_grasp

    d = design
    rest = float(aperture(d, initial_pose(d)))
    w = np.linspace(0.004, max(0.01, rest - 0.002), n)
    free = parallel_grasp(d, w, d.T_max, crawler="free")
    blocked = parallel_grasp(d, w, d.T_max, crawler="blocked")
    forces = {
        "free crawler (both fingers)": free.force,
        "blocked crawler: finger 1, centred": blocked.force_finger1,
        "blocked crawler: finger 2, centred": blocked.force_finger2,
        "blocked crawler: balanced pair": blocked.force,
    }
    holds = np.asarray(free.feasible, dtype=bool) & np.asarray(free.stopper_holds, dtype=bool)
    return grasp_force_figure(w, forces, holds, d.T_max), w, free, blocked


def statics_overview(design: Any, path: str) -> None:
    """Write the free-closing, grasp-force and slider-mode figures of a design to one image file.

    The three figures of the design report's statics sections, rendered and
    stacked top to bottom (``crawlergrip statics --plot``).

    Parameters
    ----------
    design : GripperDesign
        The design (SI).
    path : str
        Image file; any format matplotlib writes (.png, .pdf, .svg: the stacked
        picture is a raster in each).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.image import imsave

    images = []
    for make in (closing_path_of, grasp_force_of, mode_curve_of):
        fig = make(design)[0]
        canvas = FigureCanvasAgg(fig)
        fig.set_dpi(110)
        canvas.draw()
        images.append(np.asarray(canvas.buffer_rgba()))
    width = max(im.shape[1] for im in images)
    padded = [np.pad(im, ((0, 0), (0, width - im.shape[1]), (0, 0)), constant_values=255) for im in images]
    imsave(path, np.vstack(padded))
