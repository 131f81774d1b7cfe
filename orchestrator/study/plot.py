"""Accuracy against time: |error| of each QoI against wall time, the Pareto front marked."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FormatStrFormatter, NullFormatter  # noqa: E402

from .metrics import QOIS  # noqa: E402
from .pareto import pareto_front  # noqa: E402
from .table import StudyRow  # noqa: E402

PLOT_FILE = "pareto.png"
LOG_SPAN = 8.0  # wall times spanning more than this factor get a log axis


def plot_pareto(rows: list[StudyRow], path: Path, title: str = "") -> Path:
    """One panel per QoI: |relative error| (%) with its one-sigma bar against wall time."""
    keys = list(QOIS)
    ncol = 3
    nrow = math.ceil((len(keys) + 1) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.0 * ncol, 3.9 * nrow), squeeze=False)
    knobs = [k for k in dict.fromkeys(r.point.knob for r in rows) if k is not None]
    colors = {k: plt.cm.tab10(i % 10) for i, k in enumerate(knobs)}
    wall = np.array([r.wall_s for r in rows], dtype=float)
    for ax, key in zip(axes.flat, keys):
        ax.set_title(QOIS[key], fontsize=10)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("|error| vs reference (%)")
        err = np.array([abs(r.error[key].rel) * 100 for r in rows], dtype=float)
        sig = np.array([r.error[key].rel_sigma * 100 for r in rows], dtype=float)
        if not np.isfinite(err).any() or not np.isfinite(wall).any():
            reason = rows[0].qoi[key].reason or "no finite errors"
            ax.text(0.5, 0.5, "not available:\n" + textwrap.fill(reason, 45), ha="center", va="center",
                    transform=ax.transAxes, fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        front = pareto_front(wall, err)
        order = np.argsort(np.where(front, wall, np.inf))[: int(front.sum())]
        if order.size:
            ax.step(wall[order], err[order], where="post", color="0.6", lw=1.2, zorder=1, label="Pareto front")
            ax.scatter(wall[order], err[order], s=140, facecolors="none", edgecolors="0.3", zorder=3)
        for i, r in enumerate(rows):
            if not (math.isfinite(wall[i]) and math.isfinite(err[i])):
                continue
            if r.point.knob is None:
                ax.plot(wall[i], err[i], marker="*", ms=13, color="k", zorder=4, ls="none")
                continue
            c = colors[r.point.knob]
            ax.errorbar(wall[i], err[i], yerr=sig[i] if math.isfinite(sig[i]) else None,
                        marker="s" if r.wall_estimated else "o", color=c, ms=6, capsize=2, zorder=2, ls="none")
            ax.annotate(str(r.point.value), (wall[i], err[i]), textcoords="offset points", xytext=(4, 4),
                        fontsize=7, color=c)
        finite = wall[np.isfinite(wall) & (wall > 0)]
        if finite.size and finite.max() > LOG_SPAN * finite.min():
            ax.set_xscale("log")
            ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3, which="both")
    legend_ax = axes.flat[len(keys)]
    legend_ax.axis("off")
    handles = [plt.Line2D([], [], marker="*", color="k", ls="none", ms=12, label="reference")]
    handles += [plt.Line2D([], [], marker="o", color=colors[k], ls="none", label=k) for k in knobs]
    handles += [plt.Line2D([], [], marker="s", color="0.4", ls="none", label="cost estimated (window_s)"),
                plt.Line2D([], [], marker="o", mfc="none", mec="0.3", ms=11, ls="none", label="on the Pareto front")]
    legend_ax.legend(handles=handles, loc="center", fontsize=9, frameon=False)
    for ax in list(axes.flat)[len(keys) + 1:]:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
