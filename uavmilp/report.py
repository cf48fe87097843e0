"""Gap report over sweep results (``uavmilp report``), with pandas.

Per instance, the reference is the optimum where some run certified it, else
the best proven bound of any run. Per method: mean and max gap to it (in %),
how many runs are certified optimal, the median seconds, per family.

A results file is append-only: a run made again (after an error, or by newer
code) leaves its older rows in place. Every function here uses the latest row
of each ``run_id``, as the sweep does when it resumes. Files written before the
columns were renamed are read too (`OLD_COLUMN_NAMES`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import pandas as pd

from .errors import InputError

OLD_COLUMN_NAMES = {
    "fleet": "uavs",
    "seconds": "time_s",
    "additional": "additional_uavs",
    "paper_additional": "paper_additional_uavs",
    "N": "subareas",
}
"""Column names of results files before 0.2 -> their names now (the JSON names)."""

REQUIRED_COLUMNS = ("instance", "method", "uavs", "bound", "time_s", "verified")
"""Columns a results file needs for the report (after `normalise_columns`)."""

_NOT_RESULTS = "is not a uavmilp results CSV (expected a header with " + ", ".join(REQUIRED_COLUMNS) + ")"


def normalise_columns(df: pd.DataFrame) -> pd.DataFrame:
    """Rename old column names to the current ones (`OLD_COLUMN_NAMES`).

    Parameters
    ----------
    df
        Rows of a results file, old or new.

    Returns
    -------
    pandas.DataFrame
        A frame with the current names; a column already present under its new
        name is kept and the old one left as it is.
    """
    rename = {old: new for old, new in OLD_COLUMN_NAMES.items() if old in df.columns and new not in df.columns}
    return df.rename(columns=rename) if rename else df


def latest_runs(df: pd.DataFrame) -> pd.DataFrame:
    """The latest row of every ``run_id`` (rows without a run id are all kept).

    Parameters
    ----------
    df
        Rows in file order.

    Returns
    -------
    pandas.DataFrame
        In file order of the rows kept.
    """
    if "run_id" not in df.columns:
        return df
    ids = df["run_id"]
    keep = ids.isna() | (ids.astype(str) == "") | ~ids.duplicated(keep="last")
    return df[keep]


def read_results(path: str | os.PathLike[str], *, latest: bool = True) -> pd.DataFrame:
    """Read a results CSV with the current column names.

    Parameters
    ----------
    path
        A file written by ``uavmilp sweep`` (any version).
    latest
        Keep only the latest row of each run (the default; what a resumed sweep
        counts as the run's result). False: every row, in file order.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    InputError
        One line naming the file: it cannot be read, or it is not a results CSV.
    """
    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        raise InputError("results", str(path), _NOT_RESULTS) from None
    except OSError as exc:
        raise InputError("results", str(path), f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    df = normalise_columns(df)
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise InputError("results", str(path), f"{_NOT_RESULTS}; no column {missing[0]!r}")
    return latest_runs(df) if latest else df


def _verified(df: pd.DataFrame) -> pd.DataFrame:
    df = latest_runs(normalise_columns(df))
    return df[df["verified"].astype(str).str.lower() == "true"].copy()


BY = ("family", "instance", "method")
"""What ``gap_table`` groups by (``uavmilp report --by``); each groups by method too."""

FORMATS = ("markdown", "csv", "latex")
"""Output formats of the report tables (``uavmilp report --format``)."""


def gap_table(df: pd.DataFrame, by: str = "family") -> pd.DataFrame:
    """Per family (or instance, or overall) and method: runs, mean and max gap (%), certified runs, median seconds.

    Parameters
    ----------
    df
        Results rows (old or new column names; the latest row per run counts).
        Unverified runs are left out.
    by
        ``family`` (rows per family and method, the default), ``instance``
        (per instance and method, with the method's best fleet ``uavs`` and
        the instance's best proven bound ``bound``) or ``method`` (one row per
        method over every instance).

    Returns
    -------
    pandas.DataFrame
        Sorted by the grouping keys, numbers rounded: the same rows give the
        same table. Which code states the rows come from: `code_states`.

    Raises
    ------
    InputError
        For a ``by`` that is not one of `BY`.
    """
    if by not in BY:
        raise InputError("by", by, f"must be one of {', '.join(BY)}")
    ok = _verified(df)
    ok["uavs"] = pd.to_numeric(ok["uavs"])
    ok["time_s"] = pd.to_numeric(ok["time_s"])
    ok["bound"] = pd.to_numeric(ok["bound"], errors="coerce")
    best = ok.groupby("instance")["bound"].max().rename("best_bound")
    ok = ok.join(best, on="instance")
    ok["gap_pct"] = 100.0 * (ok["uavs"] - ok["best_bound"]) / ok["uavs"]
    ok["certified_opt"] = ok["uavs"] <= ok["best_bound"]
    fam = ok["family"].fillna("file").astype(str) if "family" in ok.columns else pd.Series("all", index=ok.index)
    # Instances read from files: the family is the name's leading words (grid-3x3-T36 -> grid).
    from_name = ok["instance"].astype(str).str.extract(r"^([a-z]+(?:-[a-z]+)*)", expand=False).fillna("other")
    ok["family"] = fam.where(fam != "file", from_name)
    keys = {"family": ["family", "method"], "instance": ["family", "instance", "method"], "method": ["method"]}[by]
    extra = {"uavs": ("uavs", "min"), "bound": ("best_bound", "max")} if by == "instance" else {}
    table = ok.groupby(keys, sort=True).agg(
        runs=("uavs", "size"),
        **extra,
        mean_gap_pct=("gap_pct", "mean"),
        max_gap_pct=("gap_pct", "max"),
        certified=("certified_opt", "sum"),
        median_s=("time_s", "median"),
    )
    return table.round({"mean_gap_pct": 2, "max_gap_pct": 2, "median_s": 3}).reset_index()


def format_table(table: pd.DataFrame, fmt: str = "markdown") -> str:
    """A table as markdown (GitHub pipes), CSV or a LaTeX ``tabular`` (booktabs rules).

    Parameters
    ----------
    table
        Any frame; its index is left out.
    fmt
        One of `FORMATS`.

    Returns
    -------
    str
        Without a trailing newline. Missing values are empty (CSV), ``nan``
        (markdown, as pandas writes them) or ``--`` (LaTeX).

    Raises
    ------
    InputError
        For a format that is not one of `FORMATS`.
    """
    if fmt == "markdown":
        return str(table.to_markdown(index=False))
    if fmt == "csv":
        return str(table.to_csv(index=False, lineterminator="\n")).rstrip("\n")
    if fmt == "latex":
        return latex_tabular(table)
    raise InputError("format", fmt, f"must be one of {', '.join(FORMATS)}")


_LATEX_SPECIAL = {c: "\\" + c for c in "&%$#_{}"} | {"~": r"\textasciitilde{}", "^": r"\^{}", "\\": r"\textbackslash{}"}


def _latex_cell(value: object) -> str:
    if value is None or (isinstance(value, float) and value != value) or value is pd.NA:
        return "--"
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return "".join(_LATEX_SPECIAL.get(c, c) for c in text)


def latex_tabular(table: pd.DataFrame) -> str:
    """A frame as a LaTeX ``tabular`` with booktabs rules (``\\usepackage{booktabs}``).

    Written here rather than with ``DataFrame.to_latex``, which needs jinja2,
    not a dependency of uavmilp. Numeric columns are right-aligned, others
    left-aligned; special characters are escaped.
    """
    align = "".join("r" if pd.api.types.is_numeric_dtype(table[c]) else "l" for c in table.columns)
    lines = [f"\\begin{{tabular}}{{{align}}}", "\\toprule"]
    lines.append(" & ".join(_latex_cell(c) for c in table.columns) + r" \\")
    lines.append("\\midrule")
    for row in table.itertuples(index=False):
        lines.append(" & ".join(_latex_cell(v) for v in row) + r" \\")
    lines += ["\\bottomrule", "\\end{tabular}"]
    return "\n".join(lines)


UNRECORDED = "unrecorded"
"""The code state of rows written before uavmilp recorded it."""


@dataclass(frozen=True)
class CodeStates:
    """Which code states the report's rows come from.

    ``counts`` holds (code state, rows) pairs sorted by code state; rows from
    before code states were recorded count as ``<version>+unrecorded``.
    """

    counts: tuple[tuple[str, int], ...]

    @property
    def mixed(self) -> bool:
        """True when the rows come from more than one code state (or some are unrecorded)."""
        return len(self.counts) > 1 or any(_unrecorded(s) for s, _ in self.counts)

    def line(self) -> str:
        """One line for the report: ``code state: 0.1.0+g1234abcd5678 (50 runs)``."""
        if not self.counts:
            return "code state: no verified runs"
        label = "code states" if len(self.counts) > 1 else "code state"
        return f"{label}: " + ", ".join(f"{s} ({n} runs)" for s, n in self.counts)

    def warning(self) -> str | None:
        """A one-line warning when the rows are not all from one recorded code state, else None."""
        if not self.mixed:
            return None
        if len(self.counts) == 1:
            return (
                f"the rows do not record the code that made them ({self.counts[0][0]}: written before uavmilp "
                "recorded code states); make them again with uavmilp sweep --fresh"
            )
        return (
            f"the rows come from {len(self.counts)} code states ({', '.join(s for s, _ in self.counts)}); "
            "their numbers may not be comparable: run the sweep again to redo the others, or start over with --fresh"
        )


def _unrecorded(state: str) -> bool:
    return state.rsplit("+", 1)[-1] == UNRECORDED


def code_states(df: pd.DataFrame) -> CodeStates:
    """The code states of the rows `gap_table` uses (verified, latest per run).

    Parameters
    ----------
    df
        Results rows.

    Returns
    -------
    CodeStates
    """
    ok = _verified(df)
    if "code_state" in ok.columns:
        states = ok["code_state"].fillna("").astype(str)
    else:
        states = pd.Series("", index=ok.index)
    if "version" in ok.columns:
        old = ok["version"].fillna("").astype(str) + "+" + UNRECORDED
    else:
        old = pd.Series(UNRECORDED, index=ok.index)
    states = states.where(states != "", old)
    counts = states.value_counts()
    return CodeStates(tuple((str(s), int(counts[s])) for s in sorted(counts.index)))


def report_warnings(df: pd.DataFrame) -> list[str]:
    """One-line warnings about the rows, always in the same order (for stderr).

    Parameters
    ----------
    df
        Results rows.

    Returns
    -------
    list of str
        Mixed or unrecorded code states; runs that ended in error (left out).
    """
    out = []
    w = code_states(df).warning()
    if w:
        out.append(w)
    rows = latest_runs(normalise_columns(df))
    if "status" in rows.columns:
        errors = int((rows["status"].astype(str) == "error").sum())
        if errors:
            out.append(f"{errors} runs ended in error and are left out; running the sweep again retries them")
    return out


def markdown(df: pd.DataFrame, *, provenance: bool = False, by: str = "family", fmt: str = "markdown") -> str:
    """The gap table as markdown (or CSV, or LaTeX).

    Parameters
    ----------
    df
        Results rows.
    provenance
        Add a blank line and the `CodeStates.line` below the table (a ``%``
        comment in LaTeX; never in CSV, which stays one table).
    by
        The grouping of `gap_table`.
    fmt
        One of `FORMATS`.

    Returns
    -------
    str
    """
    text = format_table(gap_table(df, by), fmt)
    if provenance and fmt != "csv":
        line = code_states(df).line()
        text += "\n\n" + ("% " + line if fmt == "latex" else line)
    return text
