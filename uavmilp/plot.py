"""Figures with matplotlib: schedule Gantt charts, cycle maps, sweep figures, gap charts.

Notebook-friendly by design: importing this module selects no backend and
touches no rcParams. Every plot function draws into the Axes it is given
(``ax=``, or ``axes=`` for the two-panel Gantt chart), creates a figure of its
own (with pyplot, constrained layout) only when none is given, returns the
:class:`~matplotlib.figure.Figure` and saves nothing; :func:`save_figure`
writes one. Axis labels come from :func:`label`: the :data:`LABELS` table,
else the key's own name and unit suffix, so a new column or method needs no
entry. A Gantt chart draws one collection per kind of action and refuses,
before drawing, a window too large to draw (:data:`GANTT_MAX_SEGMENTS`).
docs/plotting.md shows the API and explains the choices.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.collections import PathCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure, SubFigure
from matplotlib.font_manager import FontProperties
from matplotlib.legend import Legend
from matplotlib.legend_handler import HandlerTuple
from matplotlib.patches import Patch
from matplotlib.path import Path as MplPath
from matplotlib.textpath import TextPath
from matplotlib.ticker import FuncFormatter, MaxNLocator
from matplotlib.transforms import Affine2D, offset_copy

from .discretize import discretize
from .errors import InputError
from .instance import SlottedInstance
from .io import write_atomic
from .limits import DEFAULT_LIMITS, check_int
from .physical import PhysicalInstance
from .report import OLD_COLUMN_NAMES, gap_table, normalise_columns
from .schedule import CHARGE, COVER, IDLE, KIND_NAMES, MOVE, Schedule
from .verify import battery_after_slots

PathLike = str | os.PathLike[str]

#: Human labels of the keys whose label is more than their name: swept parameters
#: and results columns (with units), method names, and sweep names (the title of
#: that sweep's figure). A key not here is labelled from its name and unit suffix
#: (:func:`label`), so a new column, method or sweep plots without an entry.
LABELS: dict[str, str] = {
    # Swept parameters: the generator keys of the paper's and the benchmark sweeps.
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
    # Results columns.
    "uavs": "UAVs (verified fleet)",
    "additional_uavs": "additional UAVs (beyond one per subarea)",
    "paper_uavs": "UAVs (the paper's count)",
    "paper_additional_uavs": "additional UAVs (the paper's count)",
    "bound": "proven lower bound (UAVs)",
    "gap_pct": "gap to the best proven bound (%)",
    "time_s": "time (s)",
    "family": "instance family",
    # Methods whose name is an acronym; any other method is labelled by its name.
    "sm": "SM",
    "cle": "CLE",
    "milp": "MILP",
    # Sweep names (benchmarks/paper/*.toml, benchmarks/bench.toml).
    "fig3-cycles": "Gap to the proven lower bound on the paper's 4x4 instance",
    "fig4-energy": "Additional UAVs vs battery capacity",
    "fig5-grid": "Additional UAVs vs grid size",
    "fig6-charging": "Additional UAVs vs charging time",
    "fig7-travel": "Additional UAVs vs travel time per hop",
    "bench": "Mean gap to the best proven bound on the benchmark set",
}

#: Unit suffixes of column and parameter names and the unit a label shows
#: (``time_s`` -> "time (s)", ``hover_power_w`` -> "hover power (W)").
UNIT_SUFFIXES: dict[str, str] = {
    "s": "s",
    "ms": "ms",
    "min": "min",
    "h": "h",
    "m": "m",
    "km": "km",
    "mps": "m/s",
    "wh": "Wh",
    "kwh": "kWh",
    "w": "W",
    "j": "J",
    "kg": "kg",
    "pct": "%",
    "slots": "slots",
    "bytes": "bytes",
    "mb": "MB",
    "gb": "GB",
}

# Committed CSVs still use the old column names; the CSV and the JSON now share the new ones.
_RENAMED = OLD_COLUMN_NAMES
# The exact method's name (uavmilp.solving.EXACT): that module imports the solver, this one must not.
_EXACT_METHOD = "milp"

# Colour-blind-safe (Okabe-Ito) colours, and a marker, a line style and a hatch per method,
# so that methods differ by more than colour.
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
        The entry of :data:`LABELS`; else the name with underscores as spaces
        and a unit suffix of :data:`UNIT_SUFFIXES` as the unit
        (``"hover_power_w"`` -> "hover power (W)"); else the name with
        underscores as spaces.
    """
    key = _RENAMED.get(str(key), str(key))
    if key in LABELS:
        return LABELS[key]
    head, _, suffix = key.rpartition("_")
    unit = UNIT_SUFFIXES.get(suffix.lower()) if head.strip("_") else None
    if unit is not None:
        return f"{head.replace('_', ' ').strip()} ({unit})"
    return key.replace("_", " ")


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


def _registered_methods() -> tuple[str, ...]:
    """Every method uavmilp runs, in its ``--help`` order: the heuristics registry, then the MILP."""
    from .heuristics import HEURISTICS  # imported here: only results figures need it

    return (*HEURISTICS, _EXACT_METHOD)


def _methods(values: pd.Series) -> list[str]:
    """The methods of a results column: registered ones in registry order, then any other by name."""
    present = set(values.astype(str))
    known = [m for m in _registered_methods() if m in present]
    return known + sorted(present - set(known))


def _method_styles(methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """A colour, marker, line style and hatch per method. A registered method keeps its own in
    every figure (its place in the registry); other methods take the places after those."""
    registered = _registered_methods()
    others = [m for m in methods if m not in registered]
    styles = {}
    for method in methods:
        i = registered.index(method) if method in registered else len(registered) + others.index(method)
        k = i % len(_COLOURS)
        styles[method] = {"color": _COLOURS[k], "marker": _MARKERS[k], "ls": _LINESTYLES[k], "hatch": _HATCHES[k]}
    return styles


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


def _x_param(df: pd.DataFrame, x: str) -> str:
    """The parameter on the x axis: the swept one for ``x="value"``, else the column ``x``."""
    param = _swept_param(df) if x == "value" else x
    if param is None:
        params = sorted({str(p) for p in df["param"].dropna()} - {""}) if "param" in df.columns else []
        raise InputError(
            "results",
            params or "no param",
            "has no single numeric swept parameter to put on the x axis; "
            "results_figure() draws the gap-by-family chart for such a table",
        )
    return param


def _numeric_rows(df: pd.DataFrame, x: str, y: str) -> pd.DataFrame:
    """The verified rows with a numeric ``x``, which goes to the column ``_x``."""
    _require(df, x, y)
    ok = _verified(df)
    ok["_x"] = pd.to_numeric(ok[x], errors="coerce")
    ok = ok[ok["_x"].notna()]
    if ok.empty:
        raise InputError("results", x, "has no verified run with a numeric value to plot")
    return ok


def _draw_bound_band(ax: Axes, ok: pd.DataFrame, y: str) -> None:
    """The proven lower bound as a wide grey band, on the scale of ``y``."""
    if "bound" not in ok.columns or y not in ("additional_uavs", "uavs"):
        return
    bound = pd.to_numeric(ok["bound"], errors="coerce")
    if y == "additional_uavs":  # additional = fleet - N, so the bound moves by N too
        subareas = pd.to_numeric(ok["subareas"], errors="coerce") if "subareas" in ok.columns else np.nan
        bound = bound - subareas
    b = bound.groupby(ok["_x"]).max().dropna()
    if not b.empty:
        kw: dict[str, Any] = {"color": "0.6", "lw": 9, "alpha": 0.45, "solid_capstyle": "round", "zorder": 2}
        ax.plot(b.index, b.values, **kw, label="proven lower bound")


def _draw_method_lines(ax: Axes, ok: pd.DataFrame, y: str) -> None:
    """One line per method, each in its own lane a few points to the side, so that equal values
    stay visible side by side (the x ticks stay at the true values); the paper's own count
    (a ``paper_<y>`` column) rings its method's marker on a dotted line."""
    fig = _root(ax.figure)
    methods = _methods(ok["method"])
    styles = _method_styles(methods)
    paper_col = f"paper_{y}"
    for i, method in enumerate(methods):
        grp, st = ok[ok["method"].astype(str) == method], styles[method]
        lane = offset_copy(ax.transData, fig=fig, x=(i - (len(methods) - 1) / 2) * 4.5, y=0.0, units="points")
        common: dict[str, Any] = {"color": st["color"], "marker": st["marker"], "transform": lane, "clip_on": False}
        ver = pd.to_numeric(grp[y], errors="coerce").groupby(grp["_x"]).mean().dropna()
        line: dict[str, Any] = {"ls": st["ls"], "lw": 1.6, "ms": 7, "mec": "white", "mew": 0.7, "zorder": 3}
        ax.plot(ver.index, ver.values, **line, **common, label=f"{label(method)} (verified)")
        if paper_col not in grp.columns:
            continue
        paper = pd.to_numeric(grp[paper_col], errors="coerce").groupby(grp["_x"]).mean().dropna()
        if not paper.empty:
            ring: dict[str, Any] = {"ls": ":", "lw": 1.2, "ms": 12, "mfc": "none", "mew": 1.3, "zorder": 4}
            ax.plot(paper.index, paper.values, **ring, **common, label=f"{label(method)} (paper's count)")


def _fit_sweep_limits(ax: Axes, ok: pd.DataFrame) -> None:
    """Limits from the data (lines drawn in offset lanes confuse autoscaling), integer y ticks."""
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


def _sweep_title(df: pd.DataFrame, x: str, y: str, param: str) -> str:
    """ "<y> vs <parameter>", or the sweep's entry in LABELS, whose title names those axes."""
    what = _strip_unit(label(y))
    title = f"{what[:1].upper()}{what[1:]} vs {_strip_unit(label(param))}"
    if y == "additional_uavs" and x == "value":
        return LABELS.get(_sweep_name(df) or "", title)
    return title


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
    the true x value. Rows per value (seeds) are averaged; unverified runs
    are left out.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table (``uavmilp sweep``), old or new column names.
    x : str, default "value"
        The x column; ``"value"`` is the swept parameter named by ``param``.
    title : str, optional
        Defaults to the sweep's entry in :data:`LABELS`, else "<y> vs <x>".
    ax : matplotlib.axes.Axes, optional
        Draw here; by default a new figure.
    y : str, default "additional_uavs"
        The y column (``"uavs"`` also shows the paper's count and the bound).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        ``field="results"``: no single numeric swept parameter (use
        :func:`results_figure`), a missing column, or no verified run.
    """
    df = normalise_columns(df)
    x, y = _RENAMED.get(x, x), _RENAMED.get(y, y)
    param = _x_param(df, x)
    ok = _numeric_rows(df, x, y)
    fig, ax = _axes_or_new(ax, (8.0, 4.5))
    _draw_bound_band(ax, ok, y)
    _draw_method_lines(ax, ok, y)
    _fit_sweep_limits(ax, ok)
    ax.set_xlabel(label(param))
    ax.set_ylabel(label(y))
    ax.set_title(title if title is not None else _sweep_title(df, x, y, param))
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


def _draw_gap_bars(ax: Axes, table: pd.DataFrame, families: list[str], methods: list[str]) -> None:
    """One group of bars per family, one bar per method, each labelled with its value."""
    width = 0.8 / len(methods)
    pos = {f: i for i, f in enumerate(families)}
    styles = _method_styles(methods)
    for i, method in enumerate(methods):
        rows, st = table[table["method"] == method], styles[method]
        xs = np.array([pos[f] for f in rows["family"]]) + (i - (len(methods) - 1) / 2) * width
        style = {"color": st["color"], "hatch": st["hatch"], "edgecolor": "black", "linewidth": 0.5}
        bars = ax.bar(xs, rows["mean_gap_pct"], width, label=label(method), **style)
        ax.bar_label(bars, fmt="%.1f", fontsize=6.5, padding=1.5)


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
    _draw_gap_bars(ax, table, families, methods)
    ax.set_xticks(range(len(families)), families)
    ax.set_ylim(0, max(1.0, float(table["mean_gap_pct"].max())) * 1.15)
    ax.set_xlabel(label("family"))
    ax.set_ylabel("mean " + label("gap_pct"))
    if title is None:
        generic = "Mean gap to the best proven bound, by instance family"
        title = LABELS.get(_sweep_name(df) or "", generic) if _swept_param(df) is None else generic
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

GANTT_MAX_SEGMENTS = 1_000_000
"""Most bars (runs of one action in one row) a Gantt chart draws. Measured on 2
shared cores: at most about 30 µs and 0.8 KB per bar from drawing to a saved
PNG, PDF or SVG, so the default is at most about 30 s and 800 MB
(docs/plotting.md). Raise it with ``gantt(..., max_segments=)`` or
``uavmilp plot --max-segments``."""

_SECONDS_PER_BAR, _BYTES_PER_BAR = 30e-6, 800  # the measurement above, for the refusal's estimate

GANTT_MAX_CELLS = DEFAULT_LIMITS.max_cells
"""Most cells (UAV rows x slots) in a Gantt chart's window: the read guard's
own limit (``Limits.max_cells``), so any schedule ``uavmilp`` reads fits."""

_BAR_HEIGHT = 0.8  # of a row
_RECTS_PER_PATH = 2_000  # bars per compound path: one draw call each, and bounded rasteriser memory per call
_NUMBER_PT = 6.5  # font size of the subarea numbers on cover bars
_EDGE_MIN_SLOT_PT = 3.0  # white edges between cover bars only where a slot is this wide
_PANEL_MAX_IN = 20.0  # tallest actions panel made: rows beyond ~100 get thinner, the figure does not grow
_IMAGE_MAX_ROWS, _IMAGE_MAX_COLUMNS = 1_000, 2_000  # battery cells beyond these are shown as block minima
_RECT_CODES = np.array([MplPath.MOVETO, *[MplPath.LINETO] * 3, MplPath.CLOSEPOLY], dtype=MplPath.code_type)
_KIND_STYLE: dict[int, dict[str, Any]] = {
    IDLE: {"facecolors": _IDLE_COLOUR, "edgecolors": "none", "linewidths": 0.0},
    CHARGE: {"facecolors": "white", "edgecolors": _CHARGE_EDGE, "linewidths": 0.0, "hatch": "////"},
    MOVE: {"facecolors": _MOVE_COLOUR, "edgecolors": "none", "linewidths": 0.0},
}


@dataclass(frozen=True)
class _Window:
    """The part of a schedule a Gantt chart draws: ``rows`` (ascending) x slots ``first..stop-1``."""

    rows: np.ndarray
    first: int
    stop: int
    schedule_rows: int
    schedule_slots: int

    @property
    def slots(self) -> int:
        return self.stop - self.first

    @property
    def cells(self) -> int:
        return len(self.rows) * self.slots


@dataclass(frozen=True)
class _Runs:
    """The bars of a window, one per run of equal actions in a row (consecutive moves merged).

    ``row`` is the position in the window (0 = top), ``start`` the absolute slot,
    ``subarea`` the covered subarea (0 unless ``kind`` is COVER)."""

    row: np.ndarray
    start: np.ndarray
    length: np.ndarray
    kind: np.ndarray
    subarea: np.ndarray


def parse_slots(text: str, field: str = "--slots") -> tuple[int | None, int | None]:
    """Read a slot window ``"A:B"`` (slots A..B-1, as a Python slice), ``"A:"`` or ``":B"``.

    Parameters
    ----------
    text : str
        The window as typed.
    field : str, default "--slots"
        The name in the error.

    Returns
    -------
    tuple of (int or None, int or None)
        ``(A, B)`` for :func:`gantt`'s ``slots``; None for an open end.

    Raises
    ------
    InputError
        The text is not of that form with whole numbers from 0.
    """
    m = re.fullmatch(r"\s*(\d{0,18})\s*:\s*(\d{0,18})\s*", text)
    if m is None:
        raise InputError(field, text, "must be A:B (slots A to B-1), A: or :B, with whole numbers from 0")
    return (int(m[1]) if m[1] else None, int(m[2]) if m[2] else None)


def parse_uavs(text: str, rows: int, field: str = "--uavs") -> list[int]:
    """Read a list of UAV rows such as ``"0,3,5-9"``: numbers from 0 as the chart labels rows, ranges inclusive.

    Parameters
    ----------
    text : str
        Comma-separated row numbers and ranges ``lo-hi``.
    rows : int
        Rows of the schedule: every number must be below it.
    field : str, default "--uavs"
        The name in the error.

    Returns
    -------
    list of int
        The rows, ascending, each once.

    Raises
    ------
    InputError
        Malformed text, a range that runs backwards, or a UAV the schedule does not have.
    """
    picked: list[np.ndarray] = []
    for item in text.split(","):
        m = re.fullmatch(r"\s*(\d{1,18})\s*(?:-\s*(\d{1,18})\s*)?", item)
        if m is None:
            raise InputError(field, text, "must be UAV rows numbered from 0 and ranges, such as 0,3,5-9")
        lo, hi = int(m[1]), int(m[2] or m[1])
        if hi < lo:
            raise InputError(field, text, f"the range {lo}-{hi} runs backwards")
        if hi >= rows:  # checked before the range is expanded
            raise InputError(field, text, f"UAV {hi} is not a row of the schedule (rows 0 to {rows - 1})")
        picked.append(np.arange(lo, hi + 1))
    return [int(r) for r in np.unique(np.concatenate(picked))]


def _slot_range(total: int, slots: Any) -> tuple[int, int]:
    if slots is None:
        return 0, total
    if isinstance(slots, (str, bytes)) or not isinstance(slots, Sequence) or len(slots) != 2:
        raise InputError("slots", slots, "must be a pair (a, b): slots a to b-1, either end None")
    if any(v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer))) for v in slots):
        raise InputError("slots", slots, "must be whole numbers or None")
    first, stop = (0 if slots[0] is None else int(slots[0])), (total if slots[1] is None else int(slots[1]))
    if stop <= first:
        raise InputError("slots", slots, "the end must come after the start (slots a:b are a to b-1)")
    if first < 0 or stop > total:
        raise InputError("slots", slots, f"is outside the schedule, whose slots are 0:{total}")
    return first, stop


def _row_list(total: int, uavs: Any) -> np.ndarray:
    if uavs is None:
        return np.arange(total)
    if isinstance(uavs, (str, bytes)):
        raise InputError("uavs", uavs, "must be a sequence of row numbers (parse_uavs reads text such as '0,3,5-9')")
    rows = np.asarray(uavs)
    if rows.ndim != 1 or rows.size == 0 or not np.issubdtype(rows.dtype, np.integer):
        raise InputError("uavs", uavs, "must be a non-empty sequence of whole row numbers, from 0")
    bad = rows[(rows < 0) | (rows >= total)]
    if bad.size:
        raise InputError("uavs", uavs, f"UAV {int(bad[0])} is not a row of the schedule (rows 0 to {total - 1})")
    return np.unique(rows).astype(np.int64)


def _window(schedule: Schedule, slots: Any, uavs: Any) -> _Window:
    first, stop = _slot_range(schedule.slots, slots)
    return _Window(_row_list(schedule.rows, uavs), first, stop, schedule.rows, schedule.slots)


def _too_large(win: _Window, total: int, cost: str, limit: int, name: str) -> InputError:
    """The size guard's refusal. It names the window's longer side and the window that would fit."""
    rows, slots = len(win.rows), win.slots
    if slots >= rows:
        field, fits = "slots", f"{max(1, limit * slots // total):,} slots or fewer UAV rows"
    else:
        field, fits = "uavs", f"{max(1, limit * rows // total):,} UAV rows or fewer slots"
    flag = "--" + name.replace("_", "-")
    return InputError(
        field,
        f"{rows} UAV rows x {slots} slots",
        f"the Gantt chart would draw {cost}; the limit is {limit:,} ({name}). Narrow the window to about {fits} "
        f"(gantt's slots=(a, b) and uavs=[...]; uavmilp plot's --slots A:B and --uavs LIST), or raise {name} ({flag})",
    )


def _guard_cells(win: _Window, max_cells: int) -> None:
    if win.cells > max_cells:
        raise _too_large(win, win.cells, f"{win.cells:,} cells (UAV rows x slots)", max_cells, "max_cells")


def _guard_segments(win: _Window, segments: int, max_segments: int) -> None:
    if segments > max_segments:
        seconds, mb = segments * _SECONDS_PER_BAR, segments * _BYTES_PER_BAR / 1e6
        cost = f"{segments:,} bars (up to {seconds:,.0f} s and {mb:,.0f} MB)"
        raise _too_large(win, segments, cost, max_segments, "max_segments")


def _window_runs(schedule: Schedule, win: _Window) -> _Runs:
    """The window's bars, found on whole arrays (no loop over rows or slots)."""
    kind = schedule.kind[:, win.first : win.stop][win.rows]  # slice first: only the window is copied
    src = schedule.src[:, win.first : win.stop][win.rows]
    n_rows, n_slots = kind.shape
    change = np.ones(kind.shape, dtype=bool)  # a bar starts in every row's first slot ...
    # ... and where the action changes; consecutive moves are one bar, covers of two subareas two.
    change[:, 1:] = (kind[:, 1:] != kind[:, :-1]) | ((kind[:, 1:] == COVER) & (src[:, 1:] != src[:, :-1]))
    flat = np.flatnonzero(change)
    row, col = np.divmod(flat, n_slots)
    kinds = kind.reshape(-1)[flat]
    subarea = np.where(kinds == COVER, src.reshape(-1)[flat], 0)
    return _Runs(row, col + win.first, np.diff(flat, append=n_rows * n_slots), kinds, subarea)


def _bar_paths(row: np.ndarray, start: np.ndarray, length: np.ndarray) -> list[MplPath]:
    """Bars as compound paths of up to ``_RECTS_PER_PATH`` rectangles each."""
    x0, x1 = start.astype(float), (start + length).astype(float)
    y0, y1 = row - _BAR_HEIGHT / 2, row + _BAR_HEIGHT / 2
    verts = np.empty((len(row), 5, 2))
    verts[:, :, 0] = np.column_stack([x0, x0, x1, x1, x0])
    verts[:, :, 1] = np.column_stack([y0, y1, y1, y0, y0])
    codes = np.tile(_RECT_CODES, _RECTS_PER_PATH)
    chunks = (verts[i : i + _RECTS_PER_PATH] for i in range(0, len(row), _RECTS_PER_PATH))
    return [MplPath(chunk.reshape(-1, 2), codes[: 5 * len(chunk)]) for chunk in chunks]


def _slot_points(ax: Axes, win: _Window) -> float:
    """The width of one slot on the page, in points (the layout before drawing)."""
    return float(ax.get_position().width * _root(ax.figure).get_figwidth() * 72 / win.slots)


def _draw_actions(ax: Axes, runs: _Runs, colours: np.ndarray, win: _Window) -> None:
    """One collection per kind of action; covers coloured by subarea."""
    for kind in (IDLE, CHARGE, MOVE):
        pick = runs.kind == kind
        if pick.any():
            paths = _bar_paths(runs.row[pick], runs.start[pick], runs.length[pick])
            bars = PathCollection(paths, transform=ax.transData, label=KIND_NAMES[kind], **_KIND_STYLE[kind])
            ax.add_collection(bars, autolim=False)
    cover = np.flatnonzero(runs.kind == COVER)
    if not cover.size:
        return
    cover = cover[np.argsort(runs.subarea[cover], kind="stable")]  # one path holds bars of one subarea
    paths, faces = [], []
    for group in np.split(cover, np.flatnonzero(np.diff(runs.subarea[cover])) + 1):
        part = _bar_paths(runs.row[group], runs.start[group], runs.length[group])
        paths += part
        faces += [colours[(runs.subarea[group[0]] - 1) % len(colours)]] * len(part)
    edge = 0.4 if _slot_points(ax, win) >= _EDGE_MIN_SLOT_PT else 0.0  # edges would hide narrow bars
    bars = PathCollection(paths, transform=ax.transData, facecolors=faces, edgecolors="white", linewidths=edge)
    bars.set_label("cover")
    ax.add_collection(bars, autolim=False)


@lru_cache(maxsize=4096)
def _number_glyph(text: str) -> MplPath:
    """``text`` as a path in points, centred on the origin: one path per subarea number."""
    glyph = TextPath((0, 0), text, prop=FontProperties(size=_NUMBER_PT))
    box = glyph.get_extents()
    return glyph.transformed(Affine2D().translate(-(box.x0 + box.x1) / 2, -(box.y0 + box.y1) / 2))


def _draw_cover_numbers(ax: Axes, runs: _Runs, colours: np.ndarray, win: _Window) -> None:
    """The subarea number on every cover bar it fits in, all in one collection of glyph paths
    (one text artist per bar costs about 100 times as much)."""
    fig = _root(ax.figure)
    row_pt = ax.get_position().height * fig.get_figheight() * 72 / len(win.rows) * _BAR_HEIGHT
    cover = np.flatnonzero(runs.kind == COVER)
    if row_pt < _NUMBER_PT + 1 or not cover.size:
        return
    sub = runs.subarea[cover]
    need_pt = 0.62 * _NUMBER_PT * (np.floor(np.log10(sub)) + 1) + 3
    fit = cover[runs.length[cover] * _slot_points(ax, win) >= need_pt]
    if not fit.size:
        return
    sub = runs.subarea[fit]
    rgb = colours[(sub - 1) % len(colours)]
    light = rgb @ np.array([0.2126, 0.7152, 0.0722]) > 0.5  # black numbers on light colours
    numbers = PathCollection(
        [_number_glyph(str(j)) for j in sub],
        offsets=np.column_stack([runs.start[fit] + runs.length[fit] / 2, runs.row[fit]]),
        offset_transform=ax.transData,
        transform=Affine2D().scale(1 / 72) + fig.dpi_scale_trans,  # glyphs in points, whatever the dpi
        facecolors=np.where(light[:, None], [[0.0, 0.0, 0.0]], [[1.0, 1.0, 1.0]]),
        edgecolors="none",
        zorder=3,
    )
    numbers.set_label("cover numbers")
    ax.add_collection(numbers, autolim=False)


def _rows_text(rows: np.ndarray) -> str:
    """Rows as ranges, such as "0-5,9"."""
    cuts = np.flatnonzero(np.diff(rows) != 1) + 1
    parts = [f"{g[0]}-{g[-1]}" if len(g) > 1 else f"{g[0]}" for g in np.split(rows, cuts)]
    return ",".join(parts) if len(parts) <= 4 else f"{len(rows)} of them"


def _gantt_title(schedule: Schedule, win: _Window) -> str:
    where = []
    if win.slots != win.schedule_slots:
        where.append(f"slots {win.first}:{win.stop}")
    if len(win.rows) != win.schedule_rows:
        where.append(f"UAVs {_rows_text(win.rows)}")
    return f"{schedule.instance}: {schedule.fleet} UAVs" + (f" ({', '.join(where)})" if where else "")


def _row_ticks(ax: Axes, win: _Window, every_row: bool, nbins: int | Literal["auto"] = "auto") -> None:
    """Rows top to bottom, labelled with their schedule row numbers (from 0)."""
    n = len(win.rows)
    ax.set_ylim(n - 0.5, -0.5)
    if every_row and n <= 40:
        ax.set_yticks(range(n), [str(r) for r in win.rows])
        ax.tick_params(axis="y", labelsize=6.5 if n > 20 else 8)
        return
    ax.yaxis.set_major_locator(MaxNLocator(integer=True, nbins=nbins))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: str(win.rows[int(v)]) if 0 <= v < n else ""))


def _actions_legend(ax: Axes, runs: _Runs, colours: np.ndarray) -> None:
    """The actions the window shows; the cover entry samples the window's first subareas."""
    present = set(np.unique(runs.kind).tolist())
    sample = np.unique(runs.subarea[runs.kind == COVER])[:4]
    entries = [
        (
            COVER,
            tuple(Patch(color=colours[(j - 1) % len(colours)]) for j in sample),
            "cover (colour and number: subarea)",
        ),
        (CHARGE, Patch(facecolor="white", edgecolor=_CHARGE_EDGE, hatch="////"), "charge"),
        (MOVE, Patch(color=_MOVE_COLOUR), "move"),
        (IDLE, Patch(color=_IDLE_COLOUR), "idle"),
    ]
    shown = [(handle, text) for kind, handle, text in entries if kind in present]
    handles, texts = [h for h, _ in shown], [t for _, t in shown]
    _legend_outside(ax, handles, texts, handler_map={tuple: HandlerTuple(ndivide=None, pad=0)}, title="action")


def _block_min(values: np.ndarray) -> tuple[np.ndarray, int, int]:
    """``values`` reduced to at most _IMAGE_MAX_ROWS x _IMAGE_MAX_COLUMNS cells, each the minimum of
    its block (the lowest battery stays visible), and the block's rows and columns."""
    rs, cs = -(-values.shape[0] // _IMAGE_MAX_ROWS), -(-values.shape[1] // _IMAGE_MAX_COLUMNS)
    if rs == cs == 1:
        return values, 1, 1
    nr, nc = -(-values.shape[0] // rs), -(-values.shape[1] // cs)
    padded = np.full((nr * rs, nc * cs), np.inf)
    padded[: values.shape[0], : values.shape[1]] = values
    return padded.reshape(nr, rs, nc, cs).min(axis=(1, 3)), rs, cs


def _battery_until(inst: SlottedInstance, schedule: Schedule, stop: int) -> np.ndarray:
    """The battery of every row in slots 0..stop-1 at least. A horizon schedule is replayed only
    that far (and a charge time beyond, so that no end-of-horizon rule reaches the window): the
    replay costs time per slot, and a window early in a long schedule need not pay for the rest."""
    cut = max(stop + inst.charge_slots + 1, 3)
    if inst.mode != "horizon" or cut >= schedule.slots:
        return battery_after_slots(inst, schedule)
    head = Schedule(schedule.kind[:, :cut], schedule.src[:, :cut], schedule.dst[:, :cut], schedule.instance, "horizon")
    return battery_after_slots(replace(inst, horizon=cut - 1), head)


def _draw_battery(
    axb: Axes, inst: SlottedInstance, schedule: Schedule, win: _Window, unit: str, slot_min: float | None
) -> None:
    """The battery at the end of each slot of the window, as a heatmap with a colour bar."""
    battery = _battery_until(inst, schedule, win.stop)[:, win.first : win.stop][win.rows]
    shown, rs, cs = _block_min(battery)
    extent = (win.first, win.first + shown.shape[1] * cs, shown.shape[0] * rs - 0.5, -0.5)
    style: dict[str, Any] = {
        "aspect": "auto",
        "interpolation": "nearest",
        "cmap": "viridis",
        "vmin": 0.0,
        "vmax": inst.battery,
    }
    image = axb.imshow(shown, extent=extent, **style)
    axb.set_xlim(win.first, win.stop)
    _row_ticks(axb, win, every_row=False, nbins=6)
    axb.set_ylabel("UAV")
    axb.set_title("battery at the end of each slot", fontsize="medium", loc="left")
    # Slot 100012, not 12 + 1e5; as many ticks as such labels leave room for.
    wide_pt = 0.62 * 10 * len(str(win.stop)) + 14
    axb.xaxis.set_major_locator(
        MaxNLocator(integer=True, nbins=int(np.clip(_slot_points(axb, win) * win.slots / wide_pt, 2, 10)))
    )
    axb.ticklabel_format(axis="x", style="plain", useOffset=False)
    axb.set_xlabel(f"slot ({slot_min:g} min each)" if slot_min is not None else "slot")
    # An inset beside the panel rather than space taken from it, so both panels keep one width.
    cax = axb.inset_axes((1.01, 0.0, 0.015, 1.0))
    _root(axb.figure).colorbar(image, cax=cax, label=f"battery ({unit})")


def _guarded_runs(schedule: Schedule, win: _Window, max_segments: int, max_cells: int) -> _Runs:
    """The window's bars, or the size guard's refusal: cells are counted before the bars are found
    (both cost time and memory per cell), bars before anything is drawn."""
    _guard_cells(win, check_int("max_cells", max_cells, minimum=1, maximum=2**62))
    runs = _window_runs(schedule, win)
    _guard_segments(win, len(runs.row), check_int("max_segments", max_segments, minimum=1, maximum=2**62))
    return runs


def _draw_actions_panel(ax: Axes, runs: _Runs, colours: np.ndarray, win: _Window, title: str) -> None:
    """The top panel: the bars, the subarea numbers, the axes and the legend."""
    _draw_actions(ax, runs, colours, win)
    _draw_cover_numbers(ax, runs, colours, win)
    ax.set_xlim(win.first, win.stop)
    _row_ticks(ax, win, every_row=True)
    ax.set_ylabel("UAV (schedule row)")
    ax.set_title(title)
    _actions_legend(ax, runs, colours)


def _gantt_axes(axes: Sequence[Axes] | None, win: _Window) -> tuple[Figure, Axes, Axes]:
    """The given (actions, battery) Axes, or a new figure sized to the window."""
    if axes is not None:
        if len(axes) != 2:
            raise InputError("axes", len(axes), "needs two Axes: the actions panel and the battery panel")
        return _root(axes[0].figure), axes[0], axes[1]
    rows = len(win.rows)
    top_h, bottom_h = float(np.clip(0.2 * rows, 1.2, _PANEL_MAX_IN)), float(np.clip(0.1 * rows, 1.0, _PANEL_MAX_IN / 2))
    fig = _new_figure((float(np.clip(win.slots * 0.06, 8.0, 16.0)), top_h + bottom_h + 1.6))
    ax, axb = fig.subplots(2, 1, sharex=True, height_ratios=[top_h, bottom_h])
    return fig, ax, axb


def _slotted_for(
    instance: SlottedInstance | PhysicalInstance, schedule: Schedule
) -> tuple[SlottedInstance, float | None]:
    """The slotted instance a schedule is drawn on, checked against it, and the slot length in minutes if known."""
    slot_min = instance.slot_min if isinstance(instance, PhysicalInstance) else None
    inst = discretize(instance) if isinstance(instance, PhysicalInstance) else instance
    if schedule.rows == 0:
        raise InputError("schedule", schedule.instance, "has no UAV rows to draw")
    if schedule.slots != inst.slots:
        why = f"does not fit instance {inst.name!r}, which has {inst.slots}"
        raise InputError("schedule", f"{schedule.slots} slots", why)
    return inst, slot_min


def gantt(
    instance: SlottedInstance | PhysicalInstance,
    schedule: Schedule,
    *,
    axes: Sequence[Axes] | None = None,
    title: str | None = None,
    energy_unit: str | None = None,
    slots: tuple[int | None, int | None] | None = None,
    uavs: Sequence[int] | None = None,
    max_segments: int = GANTT_MAX_SEGMENTS,
    max_cells: int = GANTT_MAX_CELLS,
) -> Figure:
    """A schedule's actions per UAV and slot, and every UAV's battery as a heatmap.

    Top panel: a row per UAV (numbered from 0); covers coloured (and, where it
    fits, numbered) by subarea, charging hatched, moves dark, idling light grey.
    Bottom panel: the battery at the end of each slot, as a heatmap.

    Parameters
    ----------
    instance : SlottedInstance or PhysicalInstance
        The schedule's instance; a physical one is discretized and its slots
        are labelled in minutes.
    schedule : Schedule
        The schedule to draw.
    axes : sequence of two matplotlib.axes.Axes, optional
        (actions panel, battery panel); by default a new figure.
    title : str, optional
        Defaults to "<instance>: <fleet> UAVs (<window>)".
    energy_unit : str, optional
        Defaults to "Wh" for a physical instance, else "energy units".
    slots : (int or None, int or None), optional
        Draw slots ``a`` to ``b - 1`` only (a Python slice; None: that end of the schedule).
    uavs : sequence of int, optional
        Draw these rows only (from 0, as the chart labels them), in row order.
    max_segments, max_cells : int
        The size guard: most bars, and most rows x slots, in the window.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Raises
    ------
    InputError
        A bad window (``field="slots"`` or ``"uavs"``); a window past the size
        guard (the same fields, before anything is drawn); slots that do not
        match the instance; ``axes`` not two Axes.
    """
    inst, slot_min = _slotted_for(instance, schedule)
    unit = energy_unit or ("Wh" if slot_min is not None else "energy units")
    win = _window(schedule, slots, uavs)
    runs = _guarded_runs(schedule, win, max_segments, max_cells)
    fig, ax, axb = _gantt_axes(axes, win)
    colours = np.array(_palette(inst.subareas))
    _draw_actions_panel(ax, runs, colours, win, title if title is not None else _gantt_title(schedule, win))
    _draw_battery(axb, inst, schedule, win, unit, slot_min)
    return fig


# --------------------------------------------------------------------------- maps


def _map_points(points: np.ndarray | PhysicalInstance, cycles: Sequence[Sequence[int]]) -> np.ndarray:
    """The (N+1, 2) coordinates, checked, and every cycle's subareas checked against them."""
    pts = points.points_m if isinstance(points, PhysicalInstance) else np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise InputError("points", pts.shape, "must be (N+1, 2) coordinates, the station first")
    n = len(pts) - 1
    for k, c in enumerate(cycles):
        bad = [j for j in c if not 1 <= int(j) <= n]
        if bad:
            raise InputError(f"cycles[{k}]", list(c), f"subarea {bad[0]} is not in 1..{n}")
    return pts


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
    pts = _map_points(points, cycles)
    n = len(pts) - 1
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
    "GANTT_MAX_CELLS",
    "GANTT_MAX_SEGMENTS",
    "LABELS",
    "UNIT_SUFFIXES",
    "battery_after_slots",
    "check_plot_path",
    "cycle_map",
    "gantt",
    "gap_figure",
    "label",
    "parse_slots",
    "parse_uavs",
    "results_figure",
    "save_figure",
    "sweep_figure",
]
