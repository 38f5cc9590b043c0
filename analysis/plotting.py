"""Matplotlib views of the analysis result objects.

The numerical modules never import matplotlib; each result's ``.plot()``
calls a function here, which imports it on first use. Lengths are shown in
mm, forces in N.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tendon_model.errors import UnknownKeyError

__all__ = ["plot_design_score", "plot_screening", "plot_sobol", "plot_morris", "plot_local"]


def _axes(ax: Any, figsize: tuple[float, float] = (6.0, 4.0)) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def _pick(names: list[str], output: str | None, what: str) -> int:
    if output is None:
        return 0
    if output not in names:
        raise UnknownKeyError(what, output, names)
    return names.index(output)


def plot_design_score(score: Any, ax: Any = None) -> Any:
    """Per-object mean lift height (bars, mm) and each trial (dots), coloured by outcome."""
    ax = _axes(ax)
    colours = {
        "power": "tab:green",
        "pinch": "tab:blue",
        "ejected": "tab:orange",
        "dropped": "tab:red",
        "invalid": "black",
    }
    for i, o in enumerate(score.objects):
        ax.bar(i, 1e3 * o.mean_valid_lift_height, color="0.85", edgecolor="0.5")
        for h, out in zip(o.lift_heights, o.outcomes, strict=True):
            ax.plot(
                i,
                0.0 if not np.isfinite(h) else 1e3 * h,
                "o",
                color=colours.get(out, "tab:gray"),
                ms=4,
                label=out,
            )
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    ax.legend(uniq.values(), uniq.keys(), fontsize="small")
    ax.set_xticks(range(len(score.objects)), [o.object for o in score.objects], rotation=30)
    ax.set_ylabel("lift height (mm)")
    s = score.score
    ax.set_title(f"score (eq. 11) = {s:.3f}" if np.isfinite(s) else f"invalid trials: {score.n_invalid}")
    return ax


def _scaled(name: str, v: np.ndarray) -> tuple[np.ndarray, str]:
    from tendon_model.design import MM_FIELDS, N_PER_MM_FIELDS

    try:
        from tendon_model.statics.metrics import METRICS
    except ImportError:
        METRICS = {}
    if name in MM_FIELDS or METRICS.get(name, ("",))[0] == "m":
        return 1e3 * v, f"{name} (mm)"
    if name in N_PER_MM_FIELDS:
        return 1e-3 * v, f"{name} (N/mm)"
    unit = METRICS.get(name, ("",))[0] or ("N" if name == "T_pt" else "")
    return v, f"{name} ({unit})" if unit and unit != "1" else name


def plot_screening(
    result: Any, x: str = "grasp_force_min", y: str = "draw_in_band_width", ax: Any = None
) -> Any:
    """Scatter of two columns of a screening table: infeasible grey, feasible coloured by objective.

    With ``y="objective"`` only feasible designs are drawn (the objective of the others is undefined).
    """
    ax = _axes(ax)
    df = result.to_dataframe()
    for c in (x, y):
        if c not in df.columns:
            raise UnknownKeyError("screening column", c, list(df.columns))
    feas = df["feasible"].to_numpy()
    xv, xl = _scaled(x, df[x].to_numpy(dtype=float))
    yv, yl = _scaled(y, df[y].to_numpy(dtype=float))
    if y != "objective" and x != "objective":
        ax.scatter(xv[~feas], yv[~feas], s=3, c="0.8", label=f"infeasible ({(~feas).sum()})", rasterized=True)
    sc = ax.scatter(
        xv[feas],
        yv[feas],
        s=4,
        c=df["objective"].to_numpy()[feas],
        cmap="viridis",
        label=f"feasible ({feas.sum()})",
        rasterized=True,
    )
    if feas.any():
        ax.figure.colorbar(sc, ax=ax, label="objective J")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.legend(fontsize="small")
    ax.set_title(f"screening: {result.n} designs, seed {result.seed}")
    return ax


def plot_sobol(result: Any, output: str | None = None, ax: Any = None) -> Any:
    """S1 and ST bars with their confidence intervals for one output."""
    ax = _axes(ax)
    k = _pick(result.outputs, output, "output")
    d = np.arange(len(result.parameters))
    ax.bar(d - 0.2, result.S1[k], 0.4, yerr=result.S1_conf[k], label="first order S1", capsize=2)
    ax.bar(d + 0.2, result.ST[k], 0.4, yerr=result.ST_conf[k], label="total order ST", capsize=2)
    ax.set_xticks(d, result.parameters)
    ax.set_ylabel("Sobol index")
    ax.set_title(f"Sobol indices of {result.outputs[k]} (N = {result.n_base})")
    ax.legend(fontsize="small")
    return ax


def plot_morris(result: Any, output: str | None = None, ax: Any = None) -> Any:
    """mu* against sigma, one labelled point per parameter, for one output."""
    ax = _axes(ax)
    k = _pick(result.outputs, output, "output")
    ax.errorbar(result.mu_star[k], result.sigma[k], xerr=result.mu_star_conf[k], fmt="o", capsize=2)
    for j, p in enumerate(result.parameters):
        ax.annotate(p, (result.mu_star[k, j], result.sigma[k, j]), textcoords="offset points", xytext=(4, 4))
    ax.set_xlabel("mu* (per full range)")
    ax.set_ylabel("sigma")
    ax.set_title(f"Morris screening of {result.outputs[k]} (r = {result.trajectories})")
    return ax


def plot_local(result: Any, ax: Any = None) -> Any:
    """Heat map of the elasticities d ln m / d ln x (colour clipped to [-3, 3])."""
    ax = _axes(ax, figsize=(7.0, 0.35 * len(result.metrics) + 1.5))
    E = np.asarray(result.elasticity, dtype=float)
    im = ax.imshow(np.clip(E, -3, 3), cmap="RdBu_r", vmin=-3, vmax=3, aspect="auto")
    ax.set_xticks(range(len(result.parameters)), result.parameters)
    ax.set_yticks(range(len(result.metrics)), result.metrics)
    for i in range(E.shape[0]):
        for j in range(E.shape[1]):
            if np.isfinite(E[i, j]):
                ax.text(j, i, f"{E[i, j]:.2g}", ha="center", va="center", fontsize=6)
    ax.figure.colorbar(im, ax=ax, label="elasticity d ln m / d ln x")
    ax.set_title("local sensitivity")
    return ax
