"""The tables of docs/reproduction.md, made from the figure sweeps' results.

    python benchmarks/paper/tables.py

Reads benchmarks/paper/results/fig3..fig7.csv (`uavmilp sweep
benchmarks/paper/figN.toml`) and prints, per figure, the additional UAVs
(fleet - N) of every method: SM, CLE as the paper counts it and as verified
in slots, cycles-opt, spares and the MILP, with the best proven lower bound,
the continuous-time bound, and CLE's saving over SM as the paper measures it
(1 - CLE / SM in additional UAVs). The last column gives the proven optimum,
or the interval [bound, best verified fleet] where no run certified one.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from uavmilp.report import read_results

HERE = Path(__file__).resolve().parent
FIGURES = {
    "fig3": "Figure 3 (paper-4x4)",
    "fig4": "Figure 4: battery (Wh)",
    "fig5": "Figure 5: grid n x n",
    "fig6": "Figure 6: charging time (min)",
    "fig7": "Figure 7: travel time per edge = slot (min)",
}


def table(df: pd.DataFrame) -> pd.DataFrame:
    df = df.copy()
    swept = df["value"].notna() & (df["value"].astype(str) != "")
    df["x"] = df["value"].where(swept, df["instance"])
    for col in ("uavs", "additional_uavs", "paper_additional_uavs", "bound", "subareas", "continuous_bound"):
        df[col] = pd.to_numeric(df[col], errors="coerce") if col in df.columns else float("nan")
    rows = []
    for x, g in df.groupby("x", sort=False):
        by = {m: r for m, r in zip(g["method"], g.itertuples())}
        n = int(g["subareas"].max())

        bound = int(g["bound"].max())
        fleets = g.loc[g["verified"].astype(str).str.lower() == "true", "uavs"].dropna()
        best = int(fleets.min()) if len(fleets) else None
        sm, cle_paper, cle = _add(by, "sm"), _add(by, "cle", "paper_additional_uavs"), _add(by, "cle")
        cont = g["continuous_bound"].dropna()
        rows.append(
            {
                "x": x,
                "N": n,
                "SM": sm,
                "CLE (paper's count)": cle_paper,
                "CLE (verified)": cle,
                "cycles-opt": _add(by, "cycles-opt"),
                "spares": _add(by, "spares"),
                "MILP": _add(by, "milp"),
                "lower bound": bound - n,
                "continuous bound": int(cont.max()) - n if len(cont) else "-",
                "CLE vs SM, paper's count": _saving(cle_paper, sm),
                "CLE vs SM, verified": _saving(cle, sm),
                "optimum": (best - n) if best is not None and best <= bound else f"[{bound - n}, {(best or 0) - n}]",
            }
        )
    return pd.DataFrame(rows)


def _add(by: dict, method: str, col: str = "additional_uavs") -> object:
    """The additional UAVs of ``method`` in this row, or "-"."""
    r = by.get(method)
    v = None if r is None else getattr(r, col, None)
    return "-" if v is None or pd.isna(v) else int(v)


def _saving(cle: object, sm: object) -> str:
    if not isinstance(cle, int) or not isinstance(sm, int) or sm == 0:
        return "-"
    return f"{round(100 * (1 - cle / sm))} %"


def main() -> None:
    for name, title in FIGURES.items():
        df = read_results(HERE / "results" / f"{name}.csv")
        print(f"### {title}\n")
        print(table(df).to_markdown(index=False))
        print()


if __name__ == "__main__":
    main()
