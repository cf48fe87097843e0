"""uavmilp.plot: every figure's labels (with units), legend entries and data, checked on the artists."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # the tests' choice; the library itself selects no backend
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from uavmilp import InputError, discretize, plot, read_instance, solve, uniform_instance
from uavmilp.report import gap_table, read_results
from uavmilp.schedule import CHARGE, COVER, IDLE, MOVE

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "benchmarks" / "paper"
BENCH = ROOT / "benchmarks" / "results" / "bench.csv"
NEW_NAMES = {
    "fleet": "uavs",
    "seconds": "time_s",
    "additional": "additional_uavs",
    "paper_additional": "paper_additional_uavs",
    "N": "subareas",
}


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def paper_spares():
    phys = read_instance(ROOT / "instances" / "paper-4x4.json")
    return phys, solve(phys, "spares").schedule


def legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def assert_legend_outside(ax):
    ax.figure.canvas.draw()
    legend, box = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert legend.x0 >= box.x1 - 0.5, "the legend overlaps the data area"


def bar_widths(container):
    return [p.get_width() for p in container.patches]


# --------------------------------------------------------------------------- module hygiene


def test_import_leaves_matplotlib_alone():
    code = (
        "import sys, matplotlib; matplotlib.use('svg'); before = dict(matplotlib.rcParams)\n"
        "import uavmilp.plot\n"
        "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
        "assert dict(matplotlib.rcParams) == before, 'rcParams changed'\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_bad_extension_is_an_input_error_before_and_at_saving(tmp_path):
    for bad in ("fig.xyz", "fig"):
        with pytest.raises(InputError) as err:
            plot.check_plot_path(tmp_path / bad)
        assert err.value.field == "output" and "supported: " in str(err.value)
        assert all(ext in str(err.value) for ext in ("png", "pdf", "svg"))
    with pytest.raises(InputError, match="does not exist"):
        plot.check_plot_path(tmp_path / "no-such-dir" / "f.png")
    assert plot.check_plot_path(tmp_path / "f.PDF") == tmp_path / "f.PDF"

    fig = plot.cycle_map(np.array([[0, 0], [1, 0]]), [[1]])
    with pytest.raises(InputError, match=r"unknown plot format '\.xyz'"):
        plot.save_figure(fig, tmp_path / "f.xyz")
    assert list(tmp_path.iterdir()) == []  # nothing written
    out = plot.save_figure(fig, tmp_path / "f.svg")
    assert out.read_text().lstrip().startswith("<?xml") and list(tmp_path.iterdir()) == [out]


def test_label_table_covers_every_paper_sweep():
    for config in sorted(PAPER.glob("*.toml")):
        data = tomllib.loads(config.read_text())
        assert data["name"] in plot.LABELS, data["name"]
        for spec in data["instances"]:
            for key, value in spec.items():
                if isinstance(value, list) and key != "file":
                    assert "(" in plot.LABELS[key], f"{key}: no unit"
    assert plot.label("battery_wh") == "battery capacity (Wh)"
    assert plot.label("additional") == plot.label("additional_uavs")  # old names map to the new ones


# --------------------------------------------------------------------------- Gantt charts


def test_gantt_on_the_paper_schedule(paper_spares):
    phys, sched = paper_spares
    assert sched.rows == 19
    fig = plot.gantt(phys, sched)
    ax, axb = fig.axes[:2]
    assert ax.get_title() == "paper-4x4: 19 UAVs"
    assert ax.get_ylabel() == "UAV (schedule row)" and len(ax.get_yticks()) == 19
    assert legend_texts(ax) == ["cover (colour and number: subarea)", "charge", "move", "idle"]
    assert_legend_outside(ax)

    bars = {c.get_label(): c for c in ax.containers}
    assert sorted(bars) == ["charge", "cover", "idle", "move"]
    for name, kind in (("idle", IDLE), ("charge", CHARGE), ("move", MOVE), ("cover", COVER)):
        assert sum(bar_widths(bars[name])) == (sched.kind == kind).sum(), name
    # One colour per subarea; the numbers on the bars name subareas 1..16.
    colours = {p.get_facecolor() for p in bars["cover"].patches}
    assert len(colours) == phys.subareas
    numbers = {t.get_text() for t in ax.texts}
    assert numbers == {str(j) for j in range(1, phys.subareas + 1)}

    (image,) = axb.get_images()
    battery = np.asarray(image.get_array())
    assert battery.shape == (19, sched.slots)
    assert battery.min() >= 0 and battery.max() <= phys.battery_wh
    assert axb.get_xlabel() == "slot (2.5 min each)"
    assert image.colorbar is not None and image.colorbar.ax.get_ylabel() == "battery (Wh)"


def test_gantt_of_the_discretized_instance_matches(paper_spares):
    phys, sched = paper_spares
    a = plot.gantt(phys, sched).axes[1].get_images()[0].get_array()
    fig = plot.gantt(discretize(phys), sched, energy_unit="Wh")
    b = fig.axes[1].get_images()[0].get_array()
    assert np.array_equal(a, b) and fig.axes[1].get_xlabel() == "slot"
    assert fig.axes[1].get_images()[0].colorbar.ax.get_ylabel() == "battery (Wh)"


def test_gantt_draws_into_given_axes_in_energy_units():
    inst = uniform_instance(2, 12, 6, 1, 1, 1)
    sched = solve(inst, "spares").schedule
    fig, axes = plt.subplots(2, 1)
    assert plot.gantt(inst, sched, axes=axes) is fig
    image = axes[1].get_images()[0]
    assert image.colorbar.ax.get_ylabel() == "battery (energy units)"
    assert np.asarray(image.get_array()).shape == (sched.rows, sched.slots)
    first = np.asarray(image.get_array())[:, 0]
    moved = sched.kind[:, 0] == MOVE
    assert np.allclose(first[moved], 6 - 1) and np.allclose(first[~moved], 6)  # one move of 1 from a full 6
    with pytest.raises(InputError, match="two Axes"):
        plot.gantt(inst, sched, axes=[axes[0]])


def test_gantt_periodic_battery_starts_from_the_initial_states():
    inst = read_instance(ROOT / "instances" / "bench" / "grid-3x3-P20.json")
    sched = solve(inst, "spares").schedule
    assert sched.mode == "periodic" and sched.initial is not None and sched.successor is not None
    battery = np.asarray(plot.gantt(inst, sched).axes[1].get_images()[0].get_array())
    # Each row ends with at least the battery its successor starts the next period with.
    for m, s in enumerate(sched.successor):
        assert battery[m, -1] >= sched.initial[s].battery - 1e-9


def test_gantt_rejects_a_schedule_of_another_instance(paper_spares):
    _, sched = paper_spares
    with pytest.raises(InputError, match="does not fit"):
        plot.gantt(uniform_instance(2, 12, 6, 1, 1, 1), sched)


# --------------------------------------------------------------------------- cycle maps


def test_cycle_map_of_the_papers_cle_cycles():
    phys = read_instance(ROOT / "instances" / "paper-4x4.json")
    cycles = [list(c.subareas) for c in solve(phys, "cle").stats.cycles]
    fig = plot.cycle_map(phys, cycles, "paper-4x4: CLE")
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_aspect()) == ("x (m)", "y (m)", 1.0)
    lines = ax.get_lines()
    assert len(lines) == len(cycles) == 5
    assert all(line.get_xydata()[0].tolist() == [0.0, 0.0] for line in lines)  # from the station
    expected = [f"cycle {k + 1}: {' '.join(map(str, c))}" for k, c in enumerate(cycles)]
    assert legend_texts(ax) == [*expected, "subarea centre", "station"]
    assert sum(len(c.get_offsets()) for c in ax.collections) == phys.subareas + 1
    assert_legend_outside(ax)
    with pytest.raises(InputError, match=r"not in 1\.\.16"):
        plot.cycle_map(phys.points_m, [[17]])


# --------------------------------------------------------------------------- results figures


def paper_results(name):
    return pd.read_csv(PAPER / "results" / f"{name}.csv")


def test_sweep_figure_of_figure_4():
    df = paper_results("fig4")
    fig = plot.results_figure(df)
    ax = fig.axes[0]
    assert ax.get_title() == "Additional UAVs vs battery capacity"
    assert ax.get_xlabel() == "battery capacity (Wh)"
    assert ax.get_ylabel() == "additional UAVs (beyond one per subarea)"
    texts = legend_texts(ax)
    assert texts == [
        "SM (verified)",
        "SM (paper's count)",
        "CLE (verified)",
        "CLE (paper's count)",
        "cycles-opt (verified)",
        "spares (verified)",
        "MILP (verified)",
        "proven lower bound",
    ]
    assert_legend_outside(ax)
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert len(lines) == len(texts) and all(len(line.get_xdata()) == 8 for line in lines.values())
    cle = df[df["method"] == "cle"].sort_values("value")
    assert lines["CLE (verified)"].get_ydata().tolist() == cle["additional_uavs"].tolist()
    assert lines["CLE (paper's count)"].get_ydata().tolist() == cle["paper_additional_uavs"].tolist()
    milp = df[df["method"] == "milp"].sort_values("value")
    assert lines["MILP (verified)"].get_ydata().tolist() == milp["additional_uavs"].tolist()
    bound = (df["bound"] - df["subareas"]).groupby(df["value"]).max()
    assert lines["proven lower bound"].get_ydata().tolist() == bound.tolist()
    # Methods differ by marker and line style, not only colour.
    verified = [lines[t] for t in texts if t.endswith("(verified)")]
    assert len({line.get_marker() for line in verified}) == len(verified)
    assert len({str(line._unscaled_dash_pattern) for line in verified}) == len(verified)  # custom dashes too
    # SM's two lines are equal; the paper's count is a hollow ring around the verified marker.
    sm, sm_paper = lines["SM (verified)"], lines["SM (paper's count)"]
    assert sm.get_ydata().tolist() == sm_paper.get_ydata().tolist()
    assert sm_paper.get_markerfacecolor() == "none" and sm_paper.get_markersize() > sm.get_markersize()


@pytest.mark.parametrize(
    ("name", "xlabel", "title", "points"),
    [
        ("fig5", "grid side (subareas per row)", "Additional UAVs vs grid size", 5),
        ("fig6", "charging time (min)", "Additional UAVs vs charging time", 6),
        ("fig7", "travel time per hop (min)", "Additional UAVs vs travel time per hop", 6),
    ],
)
def test_sweep_figures_of_figures_5_to_7(name, xlabel, title, points):
    ax = plot.results_figure(paper_results(name)).axes[0]
    assert (ax.get_xlabel(), ax.get_title()) == (xlabel, title)
    assert len(ax.get_xticks()) == points
    # a verified line per method (SM, CLE, cycles-opt, spares, MILP), the paper's count of SM and CLE, the bound
    assert len(ax.get_lines()) == len(legend_texts(ax)) == len(set(legend_texts(ax))) == 8


def test_old_column_names_plot_the_same():
    new = paper_results("fig6")
    old = new.rename(columns={v: k for k, v in NEW_NAMES.items()}).drop(columns=["bound_source", "code_state"])
    a = [line.get_ydata().tolist() for line in plot.sweep_figure(old).axes[0].get_lines()]
    b = [line.get_ydata().tolist() for line in plot.sweep_figure(new).axes[0].get_lines()]
    assert a == b and len(a) == 8


def test_sweep_figure_into_given_axes_with_seeds_averaged():
    df = pd.DataFrame(
        {
            "sweep": "s",
            "param": "horizon",
            "value": [10, 10, 20, 20],
            "method": "milp",
            "seed": [0, 1, 0, 1],
            "uavs": [5, 7, 4, 4],
            "subareas": 3,
            "bound": [5, 6, 4, 4],
            "verified": ["True", "True", "True", "False"],
        }
    )
    df["additional_uavs"] = df["uavs"] - df["subareas"]
    fig, ax = plt.subplots()
    assert plot.sweep_figure(df, ax=ax) is fig
    assert ax.get_title() == "Additional UAVs vs horizon" and ax.get_xlabel() == "horizon (slots)"
    lines = {line.get_label(): line.get_ydata().tolist() for line in ax.get_lines()}
    assert lines == {"MILP (verified)": [3.0, 1.0], "proven lower bound": [3.0, 1.0]}


def test_gap_figure_of_the_benchmark_set():
    df = pd.read_csv(BENCH)
    assert set(df["param"]) == {"file"}  # a list of instance files, no swept parameter
    with pytest.raises(InputError, match="results_figure"):
        plot.sweep_figure(df)
    ax = plot.results_figure(df).axes[0]
    assert ax.get_title() == "Mean gap to the best proven bound on the benchmark set"
    assert ax.get_ylabel() == "mean gap to the best proven bound (%)"
    assert ax.get_xlabel() == "instance family"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["grid", "line", "random", "uniform-grid"]
    assert legend_texts(ax) == ["SM", "CLE", "cycles-opt", "spares", "MILP"]
    assert_legend_outside(ax)
    heights = {
        (fam, method): bar.get_height()
        for method, container in zip(["sm", "cle", "cycles-opt", "spares", "milp"], ax.containers)
        for fam, bar in zip(["grid", "line", "random", "uniform-grid"], container.patches)
    }
    assert len(heights) == 20
    # The same gaps as `uavmilp report`.
    for row in gap_table(read_results(BENCH)).itertuples():
        assert heights[(row.family, row.method)] == pytest.approx(row.mean_gap_pct, abs=0.005)
    assert len(ax.texts) == 20 and "0.0" in {t.get_text() for t in ax.texts}  # zero gaps are labelled too


def test_results_without_a_swept_parameter_get_a_gap_chart():
    df = paper_results("fig3")
    assert df["param"].isna().all()
    ax = plot.results_figure(df).axes[0]
    assert ax.get_title() == plot.LABELS["fig3-cycles"]
    assert sum(len(c.patches) for c in ax.containers) == 5  # one family, one bar per method
    assert legend_texts(ax) == ["SM", "CLE", "cycles-opt", "spares", "MILP"]


def test_results_with_nothing_verified_are_an_input_error():
    df = paper_results("fig4").assign(verified=False)
    with pytest.raises(InputError, match="no verified runs"):
        plot.results_figure(df)
    with pytest.raises(InputError, match="no column 'verified'"):
        plot.gap_figure(df.drop(columns="verified"))
