"""Score schedules made by anything against the library (``uavmilp score DIR``).

Every ``*.json`` file of a directory is read as a schedule (``uavmilp-schedule/1``),
matched to a library instance by the schedule's ``instance`` name, checked by
the independent verifier and compared with the library's entry:

* ``gap`` = (uavs - bound) / uavs, the fraction of the fleet above the proven
  lower bound: the gap to the optimum where the library certifies it
  (``gap_to = "optimum"``, bound = optimum), to the best proven bound
  otherwise (``gap_to = "bound"``). It is the ``gap`` of ``uavmilp solve``.
* ``gap_best_known`` = (uavs - best_known) / best_known, the fraction above the
  library's best-known fleet; negative when the schedule beats it (a new
  best-known schedule: ``uavmilp lib update`` cannot take it, but the
  library's maintainers can).

Both are None for an invalid schedule, which is reported with its first
violation. A file that cannot be scored (unreadable, truncated, an unknown
instance, a schedule of another instance's shape) is one line on stderr and
the other files are still scored.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import InputError
from .io import check_writable, read_schedule
from .library import Library, read_library
from .verify import verify

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes


@dataclass(frozen=True)
class Score:
    """One schedule file against its library entry.

    Attributes
    ----------
    file
        The schedule file's name (in the scored directory).
    instance, family
        The library instance the schedule names, and its family.
    valid
        The verifier accepts the schedule.
    uavs
        The schedule's fleet (also for an invalid schedule: the UAVs it uses).
    best_known, bound, optimal
        The library's best-known fleet, proven bound, and whether they meet.
    gap, gap_best_known, gap_to
        See the module docstring; None for an invalid schedule.
    violations, first_violation
        How many rules the schedule breaks, and the first, as the verifier words it.
    """

    file: str
    instance: str
    family: str
    valid: bool
    uavs: int
    best_known: int
    bound: int | None
    optimal: bool
    gap: float | None
    gap_best_known: float | None
    gap_to: str | None
    violations: int
    first_violation: str | None

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``uavmilp score --json``."""
        return dataclasses.asdict(self)


def score_schedule(path: str | Path, lib: Library) -> Score:
    """Score one schedule file.

    Parameters
    ----------
    path
        A schedule file.
    lib
        The library (its instances are parsed once and cached).

    Returns
    -------
    Score

    Raises
    ------
    InputError
        The file is unreadable or not a schedule, names no library instance,
        or does not fit its instance (mode, slots, actions).
    """
    schedule = read_schedule(path)
    entry = lib.get(schedule.instance)
    if entry is None:
        raise InputError("instance", schedule.instance, "is not an instance of the library")
    report = verify(lib.slotted(entry.instance), schedule)
    uavs = report.fleet
    gap = gap_best = None
    if report.ok:
        gap = (uavs - entry.bound) / uavs if entry.bound is not None and uavs else None
        gap_best = (uavs - entry.uavs) / entry.uavs
    return Score(
        file=Path(path).name,
        instance=entry.instance,
        family=entry.family,
        valid=report.ok,
        uavs=uavs,
        best_known=entry.uavs,
        bound=entry.bound,
        optimal=entry.optimal,
        gap=gap,
        gap_best_known=gap_best,
        gap_to=None if gap is None else ("optimum" if entry.optimal else "bound"),
        violations=len(report.violations),
        first_violation=str(report.violations[0]) if report.violations else None,
    )


def schedule_files(directory: str | Path) -> list[Path]:
    """The ``*.json`` files of a directory, sorted by name (not recursive).

    Raises
    ------
    InputError
        When the directory does not exist or holds no ``.json`` file.
    """
    d = Path(directory)
    if not d.is_dir():
        raise InputError("dir", str(directory), "is not a directory")
    files = sorted(p for p in d.glob("*.json") if p.is_file())
    if not files:
        raise InputError("dir", str(directory), "holds no schedule files (*.json)")
    return files


def score_directory(directory: str | Path, lib: Library | None = None) -> tuple[list[Score], list[str]]:
    """Score every schedule file of a directory.

    Parameters
    ----------
    directory
        Holds the schedule files (``*.json``).
    lib
        The library; None for the one that comes with uavmilp.

    Returns
    -------
    (list of Score, list of str)
        The scores, in file order, and one line per file that could not be
        scored (``name: why``).
    """
    lib = read_library() if lib is None else lib
    scores, errors = [], []
    for path in schedule_files(directory):
        try:
            scores.append(score_schedule(path, lib))
        except InputError as exc:
            errors.append(f"{path.name}: {exc}")
    return scores, errors


def _pct(v: float | None) -> float | None:
    return None if v is None else round(100.0 * v, 2)


def instance_table(scores: Sequence[Score]) -> pd.DataFrame:
    """One row per schedule: fleet, best-known, bound, gaps in %, and a note.

    The note is the first violation of an invalid schedule, ``optimal`` for a
    schedule at a certified optimum, ``new best-known`` for one below the
    best-known fleet.
    """
    import pandas as pd

    rows = []
    for s in scores:
        if not s.valid:
            note = f"invalid: {s.first_violation}"
        elif s.optimal and s.uavs == s.bound:
            note = "optimal"
        elif s.uavs < s.best_known:
            note = "new best-known"
        else:
            note = ""
        rows.append(
            {
                "instance": s.instance,
                "family": s.family,
                "file": s.file,
                "valid": s.valid,
                "uavs": s.uavs,
                "best_known": s.best_known,
                "bound": s.bound,
                "gap_pct": _pct(s.gap),
                "gap_to": s.gap_to or "",
                "above_best_pct": _pct(s.gap_best_known),
                "note": note,
            }
        )
    df = pd.DataFrame(rows, columns=SCORE_COLUMNS)
    df["bound"] = df["bound"].astype("Int64")
    return df


SCORE_COLUMNS = (
    "instance",
    "family",
    "file",
    "valid",
    "uavs",
    "best_known",
    "bound",
    "gap_pct",
    "gap_to",
    "above_best_pct",
    "note",
)
"""Columns of :func:`instance_table` (and of ``uavmilp score --csv``)."""


def family_table(scores: Sequence[Score]) -> pd.DataFrame:
    """Per family (and ``all``): schedules, valid ones, optima reached, mean and max gap (%), mean % above best."""
    import pandas as pd

    df = pd.DataFrame([s.to_dict() for s in scores])
    if df.empty:
        return pd.DataFrame(columns=["family", "schedules", "valid", "at_optimum", "mean_gap_pct", "max_gap_pct"])
    df["at_optimum"] = df["valid"] & df["optimal"] & (df["uavs"] == df["bound"])
    df["gap"] = pd.to_numeric(df["gap"])
    df["gap_best_known"] = pd.to_numeric(df["gap_best_known"])

    def agg(g: pd.DataFrame) -> dict[str, Any]:
        return {
            "schedules": len(g),
            "valid": int(g["valid"].sum()),
            "at_optimum": int(g["at_optimum"].sum()),
            "mean_gap_pct": _round(100 * g["gap"].mean()),
            "max_gap_pct": _round(100 * g["gap"].max()),
            "mean_above_best_pct": _round(100 * g["gap_best_known"].mean()),
        }

    rows = [{"family": f, **agg(g)} for f, g in df.groupby("family", sort=False)]
    rows.append({"family": "all", **agg(df)})
    return pd.DataFrame(rows)


def _round(v: float) -> float | None:
    import pandas as pd

    return None if pd.isna(v) else round(float(v), 2)


def plot_gaps(scores: Sequence[Score], ax: Axes | None = None, *, title: str | None = None) -> Axes:
    """A bar per schedule: its gap (%) to the optimum (solid) or to the bound (hatched); invalid ones as red crosses.

    Parameters
    ----------
    scores
        From :func:`score_directory`.
    ax
        Draw here; by default on a new figure.
    title
        Default: ``gap per schedule``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(max(6.0, 0.18 * len(scores) + 2), 4.0), layout="constrained")
        ax = fig.add_subplot()
    families = list(dict.fromkeys(s.family for s in scores))
    colours = {f: plt.get_cmap("tab10")(k % 10) for k, f in enumerate(families)}
    for x, s in enumerate(scores):
        if not s.valid or s.gap is None:
            ax.plot([x], [0], marker="x", color="tab:red", ms=7, ls="none")
            continue
        ax.bar(x, 100 * s.gap, color=colours[s.family], hatch=None if s.gap_to == "optimum" else "//", ec="0.3", lw=0.4)
    from matplotlib.patches import Patch

    handles: list[Any] = [Patch(color=colours[f], label=f) for f in families]
    handles += [Patch(fc="white", ec="0.3", hatch="//", label="to the bound (open)")]
    if any(not s.valid for s in scores):
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], marker="x", color="tab:red", ls="none", label="invalid"))
    ax.legend(handles=handles, fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    ax.set_xticks(range(len(scores)), [s.instance for s in scores], rotation=90, fontsize=6)
    ax.set_ylabel("gap (uavs - bound) / uavs, %")
    ax.set_xlim(-0.7, len(scores) - 0.3)
    ax.set_ylim(bottom=0)
    ax.grid(True, axis="y", color="0.9", lw=0.6)
    ax.set_axisbelow(True)
    ax.set_title(title or "gap per schedule")
    return ax


# --------------------------------------------------------------------------- the command line


def add_parser(subparsers: Any) -> None:
    """``uavmilp score DIR``."""
    s = subparsers.add_parser(
        "score",
        help="score a directory of schedule files against the benchmark library (docs/library.md)",
        description="Verify every *.json schedule of DIR against the library instance it names and compare its "
        "fleet with the best-known fleet and the proven bound. gap = (uavs - bound) / uavs (to the optimum where "
        "certified); above_best = (uavs - best_known) / best_known.",
    )
    s.add_argument("dir", help="directory of schedule files (uavmilp-schedule/1, *.json)")
    s.add_argument("--library", metavar="PATH", help="library directory or its index.csv (default: uavmilp's own)")
    out = s.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print a JSON list, one object per schedule")
    out.add_argument("--csv", action="store_true", help="print the per-schedule table as CSV")
    out.add_argument("--latex", action="store_true", help="print both tables as LaTeX tabulars (booktabs)")
    s.add_argument("--plot", metavar="FILE", help="draw the gaps into this image (png, pdf, svg, ...)")


def run(args: argparse.Namespace) -> int:
    """Run ``uavmilp score``: 0 all valid, 1 some invalid, 2 some file could not be scored."""
    from .report import format_table

    if args.plot:
        from .plot import check_plot_path

        check_plot_path(args.plot)
        check_writable(args.plot, "--plot")
    lib = read_library(args.library)
    scores, errors = score_directory(args.dir, lib)
    for line in errors:
        print(f"uavmilp: error: {line}", file=sys.stderr)
    if args.json:
        print(json.dumps([s.to_dict() for s in scores]))
    elif args.csv:
        print(format_table(instance_table(scores), "csv"))
    else:
        fmt = "latex" if args.latex else "markdown"
        print(format_table(instance_table(scores), fmt))
        print()
        print(format_table(family_table(scores), fmt))
    if args.plot and scores:
        from .plot import save_figure

        save_figure(plot_gaps(scores).figure, args.plot)
        print(f"uavmilp: wrote {args.plot}", file=sys.stderr)
    if errors:
        return 2
    return 0 if all(s.valid for s in scores) else 1
