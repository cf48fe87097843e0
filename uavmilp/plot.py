"""Plots with matplotlib (Agg): schedule Gantt charts, cycle maps, sweep figures."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .instance import SlottedInstance
from .schedule import CHARGE, COVER, IDLE, MOVE, Schedule
from .verify import boundary_states

COLOURS = {IDLE: "#dddddd", CHARGE: "#f2b134", COVER: "#3a7dc9", MOVE: "#d1495b"}
LABELS = {IDLE: "idle", CHARGE: "charge", COVER: "cover", MOVE: "move"}


def gantt(instance: SlottedInstance, schedule: Schedule, path: str | os.PathLike[str] | None = None) -> Any:
    """One bar per UAV and slot coloured by action, and the battery of every UAV below."""
    rows, slots = schedule.rows, schedule.slots
    fig, (ax, axb) = plt.subplots(
        2,
        1,
        figsize=(max(6, slots / 8), 2 + rows * 0.3 + 2),
        sharex=True,
        gridspec_kw={"height_ratios": [max(1, rows), 4]},
    )
    for m in range(rows):
        for kind in (IDLE, CHARGE, COVER, MOVE):
            ts = np.nonzero(schedule.kind[m] == kind)[0]
            if ts.size:
                ax.broken_barh(
                    [(int(t), 1) for t in ts],
                    (m - 0.4, 0.8),
                    color=COLOURS[kind],
                    label=LABELS[kind] if m == 0 else None,
                )
    ax.set_ylabel("UAV")
    ax.set_yticks(range(rows))
    ax.set_ylim(rows - 0.5, -0.5)
    handles = [plt.Rectangle((0, 0), 1, 1, color=COLOURS[k]) for k in (IDLE, CHARGE, COVER, MOVE)]
    ax.legend(handles, [LABELS[k] for k in (IDLE, CHARGE, COVER, MOVE)], ncol=4, loc="upper right", fontsize=8)
    ax.set_title(f"{schedule.instance}: {schedule.fleet} UAVs")
    if instance.mode == "horizon":
        states = boundary_states(instance, schedule)
        bat = np.array([s[1] for s in states])  # (slots+1, rows)
        for m in range(rows):
            axb.step(range(slots + 1), bat[:, m], where="post", lw=1)
    axb.set_ylabel("battery")
    axb.set_xlabel("slot")
    axb.set_ylim(0, instance.battery * 1.05)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def cycle_map(
    points: np.ndarray, cycles: Sequence[Sequence[int]], title: str, path: str | os.PathLike[str] | None = None
) -> Any:
    """Subarea centres and each cycle drawn from the station and back (paper Fig. 3)."""
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    ax.scatter(points[1:, 0], points[1:, 1], c="black", s=18, zorder=3)
    for j, (x, y) in enumerate(points[1:], start=1):
        ax.annotate(str(j), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.scatter([points[0, 0]], [points[0, 1]], marker="s", c="red", s=60, zorder=4, label="station")
    for k, c in enumerate(cycles):
        route = points[[0, *c, 0]]
        ax.plot(route[:, 0], route[:, 1], "-", lw=1.5, label=f"cycle {k + 1}: {' '.join(map(str, c))}")
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1, 1))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def sweep_figure(
    df: pd.DataFrame, x: str, title: str, path: str | os.PathLike[str] | None = None, y: str = "additional"
) -> Any:
    """Additional UAVs against a swept parameter, one line per method (verified
    fleets; the paper's own count dashed for the cycle heuristics)."""
    ok = df[df["verified"].astype(str).str.lower() == "true"].copy()
    ok["x"] = pd.to_numeric(ok["value"], errors="coerce") if x == "value" else ok[x]
    fig, ax = plt.subplots(figsize=(6, 4))
    for method, grp in ok.groupby("method"):
        grp = grp.sort_values("x")
        ax.plot(grp["x"], pd.to_numeric(grp[y]), marker="o", label=f"{method} (verified)")
        if "paper_additional" in grp and pd.to_numeric(grp["paper_additional"], errors="coerce").notna().any():
            ax.plot(
                grp["x"],
                pd.to_numeric(grp["paper_additional"], errors="coerce"),
                ls="--",
                marker="x",
                label=f"{method} (paper's count)",
            )
    if "bound" in ok:
        b = ok.groupby("x").apply(lambda g: pd.to_numeric(g["bound"]).max() - pd.to_numeric(g["N"]).max())
        ax.plot(b.index, b.values, ls=":", color="black", label="proven lower bound")
    ax.set_xlabel(str(df["param"].dropna().iloc[0]) if "param" in df and df["param"].notna().any() else x)
    ax.set_ylabel("additional UAVs")
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
