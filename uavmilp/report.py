"""Gap report over sweep results (``uavmilp report``), with pandas.

Per instance, the reference is the optimum where some run certified it, else
the best proven bound of any run. Per method: mean and max gap to it (in %),
how many runs are certified optimal, the median seconds, per family.
"""

from __future__ import annotations

import os

import pandas as pd

from .errors import InputError


def read_results(path: str | os.PathLike[str]) -> pd.DataFrame:
    try:
        df = pd.read_csv(path)
    except (OSError, pd.errors.EmptyDataError) as exc:
        raise InputError("results", str(path), f"cannot be read ({exc})") from None
    for col in ("instance", "method", "fleet", "bound", "seconds", "verified"):
        if col not in df.columns:
            raise InputError("results", str(path), f"has no column {col!r}")
    return df


def gap_table(df: pd.DataFrame) -> pd.DataFrame:
    ok = df[df["verified"].astype(str).str.lower() == "true"].copy()
    ok["fleet"] = pd.to_numeric(ok["fleet"])
    ok["bound"] = pd.to_numeric(ok["bound"], errors="coerce")
    best = ok.groupby("instance")["bound"].max().rename("best_bound")
    ok = ok.join(best, on="instance")
    ok["gap_pct"] = 100.0 * (ok["fleet"] - ok["best_bound"]) / ok["fleet"]
    ok["certified_opt"] = ok["fleet"] <= ok["best_bound"]
    fam = ok["family"].astype(str) if "family" in ok.columns else pd.Series("all", index=ok.index)
    # Instances read from files: the family is the name's leading words (grid-3x3-T36 -> grid).
    from_name = ok["instance"].astype(str).str.extract(r"^([a-z]+(?:-[a-z]+)*)", expand=False).fillna("other")
    ok["family"] = fam.where(fam != "file", from_name)
    table = ok.groupby(["family", "method"]).agg(
        runs=("fleet", "size"),
        mean_gap_pct=("gap_pct", "mean"),
        max_gap_pct=("gap_pct", "max"),
        certified=("certified_opt", "sum"),
        median_s=("seconds", "median"),
    )
    return table.round({"mean_gap_pct": 2, "max_gap_pct": 2, "median_s": 3}).reset_index()


def markdown(df: pd.DataFrame) -> str:
    return gap_table(df).to_markdown(index=False)
