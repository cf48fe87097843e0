"""Figures with matplotlib: schedule Gantt charts, cycle maps, sweep figures, gap charts.

Notebook-friendly by design: importing this module selects no backend and
touches no rcParams. Every plot function draws into the Axes it is given
(``ax=``, or ``axes=`` for the two-panel Gantt chart), creates a figure of its
own (with pyplot, constrained layout) only when none is given, returns the
:class:`~matplotlib.figure.Figure` and saves nothing; :func:`save_figure`
writes one. Titles and axis labels come from one table, :data:`LABELS`.
docs/plotting.md shows the API and explains the choices.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure, SubFigure
from matplotlib.legend import Legend
from matplotlib.legend_handler import HandlerTuple
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import offset_copy

from .discretize import discretize
from .errors import InputError
from .instance import SlottedInstance
from .io import write_atomic
from .physical import PhysicalInstance
from .report import OLD_COLUMN_NAMES, gap_table, normalise_columns
from .schedule import CHARGE, COVER, IDLE, MOVE, Schedule
from .verify import battery_after_slots

PathLike = str | os.PathLike[str]

#: The one table of human labels: swept parameters and results columns (with
#: units), method names, and sweep names (the title of that sweep's figure).
LABELS: dict[str, str] = {
    # Swept parameters: every generator key a sweep config accepts (uavmilp.sweep).
    "battery_wh": "battery capacity (Wh)",
    "charge_min": "charging time (min)",
    "slot_min": "travel time per hop (min)",
    "duration_min": "coverage duration (min)",
    "size": "grid side (subareas per row)",
    "rows": "grid rows (subareas)",
    "cols": "grid columns (subareas)",
    "n": "number of subareas",
    "side": "square side (distance units)",
    "horizon": "horizon (slots)",
    "battery": "battery capacity (energy units)",
    "cover": "covering energy per slot (energy units)",
    "move_base": "fixed energy per move (energy units)",
    "move_per_unit": "move energy per unit distance (energy units)",
    "step": "energy rounding step (energy units)",
    "charge_slots": "charging time (slots)",
    "seed": "seed",
    # Results columns.
    "uavs": "UAVs (verified fleet)",
    "additional_uavs": "additional UAVs (beyond one per subarea)",
    "paper_uavs": "UAVs (the paper's count)",
    "paper_additional_uavs": "additional UAVs (the paper's count)",
    "subareas": "subareas",
    "bound": "proven lower bound (UAVs)",
    "gap_pct": "gap to the best proven bound (%)",
    "time_s": "time (s)",
    "family": "instance family",
    # Methods.
    "sm": "SM",
    "cle": "CLE",
    "spares": "spares",
    "cycles-opt": "cycles-opt",
    "milp": "MILP",
    # Sweep names (benchmarks/paper/*.toml, benchmarks/bench.toml).
    "fig3-cycles": "Gap to the proven lower bound on the paper's 4x4 instance",
    "fig4-energy": "Additional UAVs vs battery capacity",
    "fig5-grid": "Additional UAVs vs grid size",
    "fig6-charging": "Additional UAVs vs charging time",
    "fig7-travel": "Additional UAVs vs travel time per hop",
    "bench": "Mean gap to the best proven bound on the benchmark set",
}

# Committed CSVs still use the old column names; the CSV and the JSON now share the new ones.
_RENAMED = OLD_COLUMN_NAMES
_PAPER_COLUMN = {"additional_uavs": "paper_additional_uavs", "uavs": "paper_uavs"}

# Colour-blind-safe (Okabe-Ito) colours, and a marker, a line style and a hatch per method,
# so that methods differ by more than colour.
_METHOD_ORDER = ("sm", "cle", "cycles-opt", "spares", "milp")
_COLOURS = ("#D55E00", "#0072B2", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442")
_MARKERS = ("s", "o", "D", "^", "v", "P", "X", "h")
_LINESTYLES: tuple[Any, ...] = ("-", "--", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (8, 2)), (0, (3, 1)), "-", "--")
_HATCHES = ("//", "\\\\", "xx", "..", "", "++", "oo", "--")

_IDLE_COLOUR, _MOVE_COLOUR, _CHARGE_EDGE = "#e6e6e6", "#404040", "#7a7a7a"


def label(key: str) -> str:
    """The human label of a parameter, column, method or sweep name.

    Parameters
    ----------
    key : str
        A swept parameter (``"battery_wh"``), a results column
        (``"additional_uavs"``; old names such as ``"additional"`` too), a
        method (``"cle"``) or a sweep name (``"fig4-energy"``).

    Returns
    -------
    str
        The entry of :data:`LABELS`, else ``key`` with underscores as spaces.
    """
    key = _RENAMED.get(key, key)
    return LABELS.get(key, key.replace("_", " "))


# --------------------------------------------------------------------------- files


def check_plot_path(path: PathLike) -> Path:
    """Check an output plot path before any work is done.

    Parameters
    ----------
    path : str or os.PathLike
        Where a figure is to be written; its extension picks the format.

    Returns
    -------
    pathlib.Path
        The path.

    Raises
    ------
    InputError
        ``field="output"``: the extension is missing or not a format
        matplotlib can write (the message lists the supported ones), or the
        directory does not exist.
    """
    return _check_path(path, FigureCanvasBase.get_supported_filetypes())


def save_figure(fig: Figure | SubFigure, path: PathLike, *, dpi: float = 150) -> Path:
    """Write a figure, in the format its extension names, atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (a SubFigure saves its whole root figure).
    path : str or os.PathLike
        The output file: ``.png``, ``.pdf``, ``.svg`` or any other format
        ``fig.canvas.get_supported_filetypes()`` lists.
    dpi : float, default 150
        Resolution of raster formats.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    InputError
        ``field="output"`` for an unsupported extension or a missing
        directory; nothing is written then.
    """
    root = _root(fig)
    target = _check_path(path, root.canvas.get_supported_filetypes())
    buf = io.BytesIO()
    root.savefig(buf, format=target.suffix[1:].lower(), dpi=dpi, bbox_inches="tight")
    write_atomic(target, buf.getvalue(), "output")  # an interrupted save leaves the old file or the new one
    return target


def _check_path(path: PathLike, supported: dict[str, str]) -> Path:
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    formats = ", ".join(sorted(supported))
    if not ext:
        raise InputError("output", str(path), f"has no file extension to name the plot format; supported: {formats}")
    if ext not in supported:
        raise InputError("output", str(path), f"unknown plot format '.{ext}'; supported: {formats}")
    if not p.parent.is_dir():
        raise InputError("output", str(path), f"the directory {str(p.parent)!r} does not exist")
    return p


# --------------------------------------------------------------------------- helpers


def _root(fig: Figure | SubFigure) -> Figure:
    while isinstance(fig, SubFigure):
        fig = fig.figure  # type: ignore[assignment]
    return fig


def _new_figure(figsize: tuple[float, float]) -> Figure:
    # pyplot only here, so that a notebook shows the figure and the import stays side-effect free.
    import matplotlib.pyplot as plt

    return plt.figure(figsize=figsize, layout="constrained")


def _axes_or_new(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        return _root(ax.figure), ax
    fig = _new_figure(figsize)
    return fig, fig.add_subplot()


def _legend_outside(
    ax: Axes, handles: Sequence[Any] | None = None, labels: Sequence[str] | None = None, **kw: Any
) -> Legend:
    """A legend to the right of the axes: it never covers data."""
    kw = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0, "frameon": False, **kw}
    if handles is None or labels is None:
        return ax.legend(fontsize="small", **kw)
    return ax.legend(handles, labels, fontsize="small", **kw)


def _palette(n: int) -> list[tuple[float, float, float]]:
    """``n`` distinct colours: tab20's strong hues, then its light ones, then tab20b and
    tab20c (greys left out, as they mean idle and moves); cycled beyond 54."""
    tab20 = [colormaps["tab20"](i) for i in (*range(0, 20, 2), *range(1, 20, 2)) if i not in (14, 15)]
    base = tab20 + [colormaps["tab20b"](i) for i in range(20)] + [colormaps["tab20c"](i) for i in range(16)]
    return [to_rgb(base[i % len(base)]) for i in range(n)]


def _text_colour(rgb: tuple[float, float, float]) -> str:
    luminance = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
    return "black" if luminance > 0.5 else "white"


def _method_style(method: str, index: int) -> dict[str, Any]:
    i = _METHOD_ORDER.index(method) if method in _METHOD_ORDER else len(_METHOD_ORDER) + index
    k = i % len(_COLOURS)
    return {"color": _COLOURS[k], "marker": _MARKERS[k], "ls": _LINESTYLES[k], "hatch": _HATCHES[k]}


def _methods(values: pd.Series) -> list[str]:
    present = list(dict.fromkeys(values.astype(str)))
    known = [m for m in _METHOD_ORDER if m in present]
    return known + sorted(m for m in present if m not in _METHOD_ORDER)


def _strip_unit(text: str) -> str:
    return re.sub(r"\s*\([^()]*\)$", "", text)


# --------------------------------------------------------------------------- results tables


def _require(df: pd.DataFrame, *columns: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError("results", sorted(map(str, df.columns)), f"has no column {missing[0]!r}")


def _verified(df: pd.DataFrame) -> pd.DataFrame:
    _require(df, "verified", "method")
    ok = df[df["verified"].astype(str).str.lower() == "true"].copy()
    if ok.empty:
        raise InputError("results", f"{len(df)} rows", "has no verified runs to plot")
    return ok


def _sweep_name(df: pd.DataFrame) -> str | None:
    if "sweep" not in df.columns:
        return None
    names = df["sweep"].dropna().astype(str).unique()
    return str(names[0]) if len(names) == 1 else None


def _swept_param(df: pd.DataFrame) -> str | None:
    """The one numeric parameter a results table sweeps, or None (none, several, or files)."""
    if "param" not in df.columns or "value" not in df.columns:
        return None
    params = {str(p).strip() for p in df["param"].dropna()} - {""}
    if len(params) != 1:
        return None
    (param,) = params
    # "a,b" is a cartesian sweep of several keys; "file" a list of instance files.
    if "," in param or param == "file":
        return None
    if pd.to_numeric(df["value"], errors="coerce").isna().any():
        return None
    return param


def sweep_figure(
    df: pd.DataFrame,
    x: str = "value",
    title: str | None = None,
    *,
    ax: Axes | None = None,
    y: str = "additional_uavs",
) -> Figure:
    """Additional UAVs against the swept parameter, one line per method.

    Methods differ by colour, marker and line style. Verified fleets are
    filled markers; the paper's own count (SM and CLE) rings the same
    method's marker, on a dotted line; the proven lower bound is a wide grey
    band. Each method is drawn in its own lane a few points to the side of
    the true x value, so that equal values stay visible side by side. Several
    rows per value (seeds) are averaged; unverified runs are left out.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table (``uavmilp sweep``), old or new column names.
    x : str, default "value"
        The column on the x axis; ``"value"`` is the swept parameter, labelled
        from the ``param`` column through :data:`LABELS`.
    title : str, optional
        Defaults to the sweep's entry in :data:`LABELS`, else
        "Additional UAVs vs <parameter>".
    ax : matplotlib.axes.Axes, optional
        Draw here; by default a new figure.
    y : str, default "additional_uavs"
        The column on the y axis (``"uavs"`` also shows the paper's count and
        the bound).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        ``field="results"``: no single numeric swept parameter (use
        :func:`results_figure` or :func:`gap_figure`), a missing column, or
        no verified run.
    """
    df = normalise_columns(df)
    x, y = _RENAMED.get(x, x), _RENAMED.get(y, y)
    param = _swept_param(df) if x == "value" else x
    if param is None:
        params = sorted({str(p) for p in df["param"].dropna()} - {""}) if "param" in df.columns else []
        raise InputError(
            "results",
            params or "no param",
            "has no single numeric swept parameter to put on the x axis; "
            "results_figure() draws the gap-by-family chart for such a table",
        )
    _require(df, x, y)
    ok = _verified(df)
    ok["_x"] = pd.to_numeric(ok[x], errors="coerce")
    ok = ok[ok["_x"].notna()]
    if ok.empty:
        raise InputError("results", x, "has no verified run with a numeric value to plot")
    fig, ax = _axes_or_new(ax, (8.0, 4.5))

    if "bound" in ok.columns and y in ("additional_uavs", "uavs"):
        bound = pd.to_numeric(ok["bound"], errors="coerce")
        if y == "additional_uavs":  # additional = fleet - N, so the bound moves by N too
            subareas = pd.to_numeric(ok["subareas"], errors="coerce") if "subareas" in ok.columns else np.nan
            bound = bound - subareas
        b = bound.groupby(ok["_x"]).max().dropna()
        if not b.empty:
            ax.plot(
                b.index,
                b.values,
                color="0.6",
                lw=9,
                alpha=0.45,
                solid_capstyle="round",
                zorder=2,
                label="proven lower bound",
            )

    # Equal values must stay visible: each method gets its own lane a few points to the side
    # (the x ticks stay at the true values), and the paper's count rings its method's marker.
    methods = _methods(ok["method"])
    for i, method in enumerate(methods):
        grp = ok[ok["method"].astype(str) == method]
        st = _method_style(method, i)
        lane = offset_copy(ax.transData, fig=fig, x=(i - (len(methods) - 1) / 2) * 4.5, y=0.0, units="points")
        common = {"color": st["color"], "marker": st["marker"], "transform": lane, "clip_on": False}
        ver = pd.to_numeric(grp[y], errors="coerce").groupby(grp["_x"]).mean().dropna()
        ax.plot(
            ver.index,
            ver.values,
            ls=st["ls"],
            lw=1.6,
            ms=7,
            mec="white",
            mew=0.7,
            zorder=3,
            **common,
            label=f"{label(method)} (verified)",
        )
        paper_col = _PAPER_COLUMN.get(y)
        if paper_col and paper_col in grp.columns:
            paper = pd.to_numeric(grp[paper_col], errors="coerce").groupby(grp["_x"]).mean().dropna()
            if not paper.empty:
                ax.plot(
                    paper.index,
                    paper.values,
                    ls=":",
                    lw=1.2,
                    ms=12,
                    mfc="none",
                    mew=1.3,
                    zorder=4,
                    **common,
                    label=f"{label(method)} (paper's count)",
                )

    # Lines drawn in offset lanes confuse autoscaling: set the limits from the data.
    xs = np.sort(ok["_x"].unique())
    ys = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()] or [np.zeros(1)])
    xpad = 0.05 * (xs[-1] - xs[0]) if xs[-1] > xs[0] else 0.5
    ytop = float(np.nanmax(ys)) if np.isfinite(ys).any() else 1.0
    ax.set_xlim(xs[0] - xpad, xs[-1] + xpad)
    ax.set_ylim(min(0.0, float(np.nanmin(ys))), ytop + max(0.5, 0.06 * ytop))
    if len(xs) <= 12:
        ax.set_xticks(xs, [f"{v:g}" for v in xs])
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(True, color="0.9", lw=0.6)
    ax.set_axisbelow(True)
    ax.set_xlabel(label(param))
    ax.set_ylabel(label(y))
    sweep = _sweep_name(df)
    if title is None:
        what = _strip_unit(label(y))
        title = f"{what[:1].upper()}{what[1:]} vs {_strip_unit(label(param))}"
        if y == "additional_uavs" and x == "value":  # the sweep's own title names these axes
            title = LABELS.get(sweep or "", title)
    ax.set_title(title)
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda k: labels[k] == "proven lower bound")  # the bound last
    _legend_outside(ax, [handles[k] for k in order], [labels[k] for k in order])
    return fig


def _gap_by_family(df: pd.DataFrame) -> pd.DataFrame:
    """Mean gap (%) per family and method: `uavmilp.report.gap_table`, the report's own numbers."""
    _require(normalise_columns(df), "instance", "uavs", "bound", "verified", "method")
    table = gap_table(df)
    table = table[table["mean_gap_pct"].notna()]
    if table.empty:
        raise InputError("results", f"{len(df)} rows", "has no verified run with a proven bound to measure a gap to")
    return table[["family", "method", "mean_gap_pct", "runs"]].reset_index(drop=True)


def gap_figure(df: pd.DataFrame, ax: Axes | None = None, *, title: str | None = None) -> Figure:
    """Mean gap to the best proven bound per method, grouped by instance family.

    Each bar carries its value, so a zero gap is visible too; methods differ
    by colour and hatch. The gap is the one ``uavmilp report`` prints.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table, old or new column names.
    ax : matplotlib.axes.Axes, optional
        Draw here; by default a new figure.
    title : str, optional
        Defaults to the sweep's entry in :data:`LABELS` for a sweep without
        a swept parameter, else a generic one.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        ``field="results"``: a missing column, no verified run, or no proven
        bound.
    """
    df = normalise_columns(df)
    table = _gap_by_family(df)
    families = sorted(table["family"].unique())
    methods = _methods(table["method"])
    fig, ax = _axes_or_new(ax, (max(6.5, 0.32 * len(families) * len(methods) + 3.0), 4.5))
    width = 0.8 / len(methods)
    pos = {f: i for i, f in enumerate(families)}
    top = float(table["mean_gap_pct"].max())
    for i, method in enumerate(methods):
        rows = table[table["method"] == method]
        st = _method_style(method, i)
        xs = np.array([pos[f] for f in rows["family"]]) + (i - (len(methods) - 1) / 2) * width
        bars = ax.bar(
            xs,
            rows["mean_gap_pct"],
            width,
            label=label(method),
            color=st["color"],
            hatch=st["hatch"],
            edgecolor="black",
            linewidth=0.5,
        )
        ax.bar_label(bars, fmt="%.1f", fontsize=6.5, padding=1.5)
    ax.set_xticks(range(len(families)), families)
    ax.set_ylim(0, max(1.0, top) * 1.15)
    ax.set_xlabel(label("family"))
    ax.set_ylabel("mean " + label("gap_pct"))
    sweep = _sweep_name(df)
    if title is None:
        generic = "Mean gap to the best proven bound, by instance family"
        title = LABELS.get(sweep or "", generic) if _swept_param(df) is None else generic
    ax.set_title(title)
    ax.grid(True, axis="y", color="0.9", lw=0.6)
    ax.set_axisbelow(True)
    _legend_outside(ax, title="method")
    return fig


def results_figure(df: pd.DataFrame, ax: Axes | None = None, *, title: str | None = None) -> Figure:
    """The right figure for a results table.

    A table that sweeps one numeric parameter gets :func:`sweep_figure`;
    any other (no swept parameter, a list of instance files, several keys
    swept together) gets :func:`gap_figure`.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table (``uavmilp sweep``), old or new column names.
    ax : matplotlib.axes.Axes, optional
        Draw here; by default a new figure.
    title : str, optional
        Overrides the title from :data:`LABELS`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        ``field="results"``: a missing column, or nothing verified to plot.
    """
    df = normalise_columns(df)
    if _swept_param(df) is not None:
        return sweep_figure(df, title=title, ax=ax)
    return gap_figure(df, ax, title=title)


# --------------------------------------------------------------------------- schedules


def _runs(schedule: Schedule, m: int) -> list[tuple[int, int, int, int]]:
    """(start, length, kind, subarea) of each run of equal actions of row ``m`` (moves merged)."""
    kind, src = schedule.kind[m], schedule.src[m]
    key = kind.astype(np.int64) * 1_000_000 + np.where(kind == COVER, src, 0)
    cuts = np.flatnonzero(np.diff(key)) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [schedule.slots]])
    return [(int(s), int(e - s), int(kind[s]), int(src[s])) for s, e in zip(starts, ends) if e > s]


def gantt(
    instance: SlottedInstance | PhysicalInstance,
    schedule: Schedule,
    *,
    axes: Sequence[Axes] | None = None,
    title: str | None = None,
    energy_unit: str | None = None,
) -> Figure:
    """A schedule's actions per UAV and slot, and every UAV's battery as a heatmap.

    Top panel: one row per UAV; covering slots are coloured by subarea and
    long runs carry the subarea number; charging is hatched, moves dark,
    idling light grey. Bottom panel: the battery at the end of each slot, one
    row per UAV aligned with the top panel, with a colour bar in the
    instance's energy unit (readable at 20-40 UAVs, unlike one line per UAV).

    Parameters
    ----------
    instance : SlottedInstance or PhysicalInstance
        The instance the schedule was made for; a physical one is discretized
        (``uavmilp.discretize.discretize``) and its slots are labelled in
        minutes.
    schedule : Schedule
        The schedule to draw.
    axes : sequence of two matplotlib.axes.Axes, optional
        (actions panel, battery panel); by default a new figure.
    title : str, optional
        Defaults to "<instance>: <fleet> UAVs".
    energy_unit : str, optional
        The battery's unit: defaults to "Wh" for a physical instance, else
        "energy units" (pass "Wh" for a slotted instance discretized before).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        The schedule's slots do not match the instance, or ``axes`` is not
        two Axes.
    """
    physical = isinstance(instance, PhysicalInstance)
    unit = energy_unit or ("Wh" if physical else "energy units")
    slot_min = instance.slot_min if isinstance(instance, PhysicalInstance) else None
    inst = discretize(instance) if isinstance(instance, PhysicalInstance) else instance
    rows, slots = schedule.rows, schedule.slots
    if rows == 0:
        raise InputError("schedule", schedule.instance, "has no UAV rows to draw")
    if slots != inst.slots:
        raise InputError("schedule", f"{slots} slots", f"does not fit instance {inst.name!r}, which has {inst.slots}")

    if axes is None:
        top_h, bottom_h = max(1.2, 0.2 * rows), max(1.0, 0.1 * rows)
        fig = _new_figure((float(np.clip(slots * 0.06, 8.0, 16.0)), top_h + bottom_h + 1.6))
        ax, axb = fig.subplots(2, 1, sharex=True, height_ratios=[top_h, bottom_h])
    else:
        if len(axes) != 2:
            raise InputError("axes", len(axes), "needs two Axes: the actions panel and the battery panel")
        ax, axb = axes
        fig = _root(ax.figure)

    colours = _palette(inst.subareas)
    bars: dict[int, tuple[list[float], list[float], list[float], list[Any]]] = {
        k: ([], [], [], []) for k in (IDLE, CHARGE, MOVE, COVER)
    }
    covers: list[tuple[int, int, int, int]] = []
    for m in range(rows):
        for start, length, kind, j in _runs(schedule, m):
            y, left, width, colour = bars[kind]
            y.append(m)
            left.append(start)
            width.append(length)
            if kind == COVER:
                colour.append(colours[(j - 1) % len(colours)])
                covers.append((m, start, length, j))
    styles = {
        IDLE: {"color": _IDLE_COLOUR, "label": "idle"},
        CHARGE: {"color": "white", "edgecolor": _CHARGE_EDGE, "hatch": "////", "label": "charge"},
        MOVE: {"color": _MOVE_COLOUR, "label": "move"},
    }
    for kind in (IDLE, CHARGE, MOVE):
        y, left, width, _ = bars[kind]
        ax.barh(y, width, left=left, height=0.8, linewidth=0.0, **styles[kind])  # type: ignore[arg-type]
    y, left, width, colour = bars[COVER]
    ax.barh(y, width, left=left, height=0.8, color=colour, edgecolor="white", linewidth=0.4, label="cover")

    # Label a cover run with its subarea when the number fits inside the bar.
    axes_width_in = ax.get_position().width * fig.get_figwidth()
    for m, start, length, j in covers:
        need_in = (0.62 * 6.5 * len(str(j)) + 3) / 72
        if length * axes_width_in / slots >= need_in:
            ax.text(
                start + length / 2,
                m,
                str(j),
                ha="center",
                va="center",
                fontsize=6.5,
                color=_text_colour(colours[(j - 1) % len(colours)]),
                clip_on=True,
            )

    ax.set_xlim(0, slots)
    ax.set_ylim(rows - 0.5, -0.5)
    if rows <= 40:
        ax.set_yticks(range(rows))
        ax.tick_params(axis="y", labelsize=6.5 if rows > 20 else 8)
    else:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("UAV (schedule row)")
    ax.set_title(title if title is not None else f"{schedule.instance}: {schedule.fleet} UAVs")
    sample = [Patch(color=colours[i % len(colours)]) for i in range(min(4, len(colours)))]
    handles = [
        tuple(sample),
        Patch(facecolor="white", edgecolor=_CHARGE_EDGE, hatch="////"),
        Patch(color=_MOVE_COLOUR),
        Patch(color=_IDLE_COLOUR),
    ]
    _legend_outside(
        ax,
        handles,
        ["cover (colour and number: subarea)", "charge", "move", "idle"],
        handler_map={tuple: HandlerTuple(ndivide=None, pad=0)},
        title="action",
    )

    battery = battery_after_slots(inst, schedule)
    image = axb.imshow(
        battery,
        aspect="auto",
        interpolation="nearest",
        cmap="viridis",
        vmin=0.0,
        vmax=inst.battery,
        extent=(0, slots, rows - 0.5, -0.5),
    )
    axb.set_ylim(rows - 0.5, -0.5)
    axb.yaxis.set_major_locator(MaxNLocator(integer=True, nbins=6))
    axb.set_ylabel("UAV")
    axb.set_title("battery at the end of each slot", fontsize="medium", loc="left")
    axb.xaxis.set_major_locator(MaxNLocator(integer=True))
    axb.set_xlabel(f"slot ({slot_min:g} min each)" if slot_min is not None else "slot")
    # An inset beside the panel rather than space taken from it, so both panels keep one width.
    cax = axb.inset_axes((1.01, 0.0, 0.015, 1.0))
    fig.colorbar(image, cax=cax, label=f"battery ({unit})")
    return fig


# --------------------------------------------------------------------------- maps


def cycle_map(
    points: np.ndarray | PhysicalInstance,
    cycles: Sequence[Sequence[int]],
    title: str | None = None,
    *,
    ax: Axes | None = None,
) -> Figure:
    """Subarea centres and each cycle flown from the station and back (the paper's Figure 3).

    Parameters
    ----------
    points : numpy.ndarray or PhysicalInstance
        (N+1, 2) coordinates in metres, the station first (``points_m`` of a
        physical instance), or the physical instance itself.
    cycles : sequence of sequences of int
        Subareas (1..N) of each cycle in flying order.
    title : str, optional
        Defaults to "<k> cycles over <N> subareas".
    ax : matplotlib.axes.Axes, optional
        Draw here; by default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        ``points`` is not (N+1, 2), or a cycle names a subarea outside 1..N.
    """
    pts = points.points_m if isinstance(points, PhysicalInstance) else np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise InputError("points", pts.shape, "must be (N+1, 2) coordinates, the station first")
    n = len(pts) - 1
    for k, c in enumerate(cycles):
        bad = [j for j in c if not 1 <= int(j) <= n]
        if bad:
            raise InputError(f"cycles[{k}]", list(c), f"subarea {bad[0]} is not in 1..{n}")
    fig, ax = _axes_or_new(ax, (7.5, 5.5))
    colours = _palette(len(cycles))
    for k, c in enumerate(cycles):
        route = pts[[0, *c, 0]]
        ax.plot(
            route[:, 0],
            route[:, 1],
            color=colours[k],
            ls=_LINESTYLES[(k // 10) % 4],
            lw=1.6,
            label=f"cycle {k + 1}: {' '.join(map(str, c))}",
        )
    ax.scatter(pts[1:, 0], pts[1:, 1], c="black", s=18, zorder=3, label="subarea centre")
    for j, (px, py) in enumerate(pts[1:], start=1):
        ax.annotate(str(j), (px, py), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.scatter([pts[0, 0]], [pts[0, 1]], marker="s", c="red", s=60, zorder=4, label="station")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title if title is not None else f"{len(cycles)} cycles over {n} subareas")
    _legend_outside(ax)
    return fig


__all__ = [
    "LABELS",
    "battery_after_slots",
    "check_plot_path",
    "cycle_map",
    "gantt",
    "gap_figure",
    "label",
    "results_figure",
    "save_figure",
    "sweep_figure",
]
