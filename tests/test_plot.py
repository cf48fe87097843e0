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


def bars(ax):
    """kind -> (rows, lefts, widths) of every bar, read back from the one collection per kind."""
    out = {}
    for c in ax.collections:
        if c.get_label() in ("idle", "charge", "move", "cover"):
            v = np.concatenate([p.vertices.reshape(-1, 5, 2) for p in c.get_paths()])
            out[c.get_label()] = ((v[:, 0, 1] + v[:, 1, 1]) / 2, v[:, 0, 0], v[:, 2, 0] - v[:, 0, 0])
    return out


def cover_numbers(ax):
    """(x, row, number) of the subarea numbers, read back from their one collection of glyphs."""
    (c,) = [c for c in ax.collections if c.get_label() == "cover numbers"]
    glyphs = {id(plot._number_glyph(str(j))): j for j in range(1, 100)}
    return [(x, y, glyphs[id(p)]) for (x, y), p in zip(c.get_offsets(), c.get_paths())]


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
                    assert "(" in plot.label(key), f"{key}: no unit"
    assert plot.label("battery_wh") == "battery capacity (Wh)"
    assert plot.label("additional") == plot.label("additional_uavs")  # old names map to the new ones


@pytest.mark.parametrize(
    ("key", "text"),
    [
        ("hover_power_w", "hover power (W)"),  # not in LABELS: the name and its unit suffix
        ("wind_speed_mps", "wind speed (m/s)"),
        ("solve_time_ms", "solve time (ms)"),
        ("overhead_pct", "overhead (%)"),
        ("spares", "spares"),  # a method is labelled by its name
        ("cycles-opt", "cycles-opt"),
        ("max_depth", "max depth"),  # no unit suffix
        ("_s", " s"),  # a bare suffix is no unit
        ("milp", "MILP"),
    ],
)
def test_labels_not_in_the_table_come_from_the_name_and_unit(key, text):
    assert plot.label(key) == text


# --------------------------------------------------------------------------- Gantt charts


def test_gantt_on_the_paper_schedule(paper_spares):
    phys, sched = paper_spares
    assert sched.rows == 19
    fig = plot.gantt(phys, sched)
    ax, axb = fig.axes[:2]
    assert ax.get_title() == "paper-4x4: 19 UAVs"
    assert ax.get_ylabel() == "UAV (schedule row)" and len(ax.get_yticks()) == 19
    assert [t.get_text() for t in ax.get_yticklabels()] == [str(m) for m in range(19)]  # rows from 0
    assert ax.get_xlim() == (0, sched.slots)
    assert legend_texts(ax) == ["cover (colour and number: subarea)", "charge", "move", "idle"]
    assert_legend_outside(ax)

    drawn = bars(ax)
    assert sorted(drawn) == ["charge", "cover", "idle", "move"]
    for name, kind in (("idle", IDLE), ("charge", CHARGE), ("move", MOVE), ("cover", COVER)):
        assert drawn[name][2].sum() == (sched.kind == kind).sum(), name
    # One collection per kind (and one for the numbers), not one artist per bar.
    assert len(ax.collections) == 5 and not ax.patches and not ax.texts
    # One colour per subarea; the numbers on the bars name subareas 1..16, each on a bar of its subarea.
    cover = next(c for c in ax.collections if c.get_label() == "cover")
    assert len({tuple(f) for f in cover.get_facecolors()}) == phys.subareas
    numbers = cover_numbers(ax)
    assert {j for _, _, j in numbers} == set(range(1, phys.subareas + 1))
    for x, y, j in numbers:
        assert sched.kind[int(y), int(x)] == COVER and sched.src[int(y), int(x)] == j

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
    # A window of a periodic schedule shows the same battery (periodic rows are replayed whole).
    window = plot.gantt(inst, sched, slots=(3, 11), uavs=[1, 2]).axes[1].get_images()[0].get_array()
    assert np.array_equal(np.asarray(window), battery[[1, 2], 3:11])


def test_gantt_rejects_a_schedule_of_another_instance(paper_spares):
    _, sched = paper_spares
    with pytest.raises(InputError, match="does not fit"):
        plot.gantt(uniform_instance(2, 12, 6, 1, 1, 1), sched)


# --------------------------------------------------------------------------- Gantt windows and size guard


def test_a_windowed_gantt_has_the_windows_rows_and_slots(paper_spares):
    phys, sched = paper_spares
    full = np.asarray(plot.gantt(phys, sched).axes[1].get_images()[0].get_array())
    rows = [0, 2, 3, 4, 5, 11]
    fig = plot.gantt(phys, sched, slots=(40, 100), uavs=[11, 5, 4, 3, 2, 0, 3])  # any order, repeats once
    ax, axb = fig.axes[:2]
    assert ax.get_title() == "paper-4x4: 19 UAVs (slots 40:100, UAVs 0,2-5,11)"
    assert ax.get_xlim() == (40, 100) and axb.get_xlim() == (40, 100)
    assert ax.get_ylim() == (5.5, -0.5) and [t.get_text() for t in ax.get_yticklabels()] == list(map(str, rows))
    drawn = bars(ax)
    for name, kind in (("idle", IDLE), ("charge", CHARGE), ("move", MOVE), ("cover", COVER)):
        assert drawn[name][2].sum() == (sched.kind[rows, 40:100] == kind).sum(), name
        assert drawn[name][1].min() >= 40 and (drawn[name][1] + drawn[name][2]).max() <= 100
    assert sorted(set(drawn["cover"][0].round().astype(int))) == list(range(6))
    # The battery panel is the full chart's battery in the window (a horizon schedule is replayed only that far).
    (image,) = axb.get_images()
    assert np.array_equal(np.asarray(image.get_array()), full[rows, 40:100])
    assert image.get_extent() == [40, 100, 5.5, -0.5]
    assert [t.get_text() for t in axb.get_yticklabels() if t.get_text()] == [str(r) for r in (0, 2, 3, 4, 5, 11)]


def test_the_legend_follows_the_window(paper_spares):
    phys, sched = paper_spares
    assert (sched.kind[0, 2:20] == COVER).all()
    ax = plot.gantt(phys, sched, slots=(2, 20), uavs=[0]).axes[0]
    assert legend_texts(ax) == ["cover (colour and number: subarea)"]
    assert len(ax.get_legend().legend_handles) == 1
    ax = plot.gantt(phys, sched, slots=(27, 35), uavs=[0]).axes[0]
    assert legend_texts(ax) == ["cover (colour and number: subarea)", "charge", "move", "idle"]


def test_an_open_ended_slot_window(paper_spares):
    phys, sched = paper_spares
    assert plot.gantt(phys, sched, slots=(150, None)).axes[0].get_xlim() == (150, sched.slots)
    assert plot.gantt(phys, sched, slots=(None, 10)).axes[0].get_xlim() == (0, 10)


@pytest.mark.parametrize(
    ("window", "field", "match"),
    [
        ({"slots": (50, 40)}, "slots", "end must come after the start"),
        ({"slots": (40, 40)}, "slots", "end must come after the start"),
        ({"slots": (-1, 10)}, "slots", "outside the schedule, whose slots are 0:194"),
        ({"slots": (0, 195)}, "slots", "outside the schedule"),
        ({"slots": (0.5, 10)}, "slots", "whole numbers"),
        ({"slots": (True, 10)}, "slots", "whole numbers"),
        ({"slots": "0:10"}, "slots", "a pair"),
        ({"slots": (1, 2, 3)}, "slots", "a pair"),
        ({"uavs": [0, 19]}, "uavs", r"UAV 19 is not a row of the schedule \(rows 0 to 18\)"),
        ({"uavs": [-1]}, "uavs", "UAV -1 is not a row"),
        ({"uavs": []}, "uavs", "non-empty"),
        ({"uavs": [1.0]}, "uavs", "whole row numbers"),
        ({"uavs": "0-3"}, "uavs", "parse_uavs"),
    ],
)
def test_bad_windows_are_input_errors_naming_the_option(paper_spares, window, field, match):
    phys, sched = paper_spares
    before = plt.get_fignums()
    with pytest.raises(InputError, match=match) as err:
        plot.gantt(phys, sched, **window)
    assert err.value.field == field and plt.get_fignums() == before  # nothing drawn


def test_window_text_is_parsed_or_refused():
    assert plot.parse_slots("10:20") == (10, 20) and plot.parse_slots(" 5 : ") == (5, None)
    assert plot.parse_slots(":7") == (None, 7)
    assert plot.parse_uavs("1,3,5-9", 10) == [1, 3, 5, 6, 7, 8, 9]
    assert plot.parse_uavs("4, 0-1 ,4", 10) == [0, 1, 4]
    for bad in ("10", "a:b", "1:2:3", "-1:5", "1.5:3", ""):
        with pytest.raises(InputError, match="must be A:B") as err:
            plot.parse_slots(bad)
        assert err.value.field == "--slots"
    for bad, match in (("1,,2", "such as 0,3,5-9"), ("x", "such as"), ("-3", "such as"), ("5-3", "runs backwards")):
        with pytest.raises(InputError, match=match):
            plot.parse_uavs(bad, 10)
    with pytest.raises(InputError, match="UAV 10 is not a row") as err:
        plot.parse_uavs("0-10", 10)  # refused before the range is expanded
    assert err.value.field == "--uavs"
    with pytest.raises(InputError, match="UAV 999999999999 is not a row"):
        plot.parse_uavs("0-999999999999", 10)


def test_the_size_guard_counts_bars_and_cells_before_drawing(paper_spares):
    phys, sched = paper_spares
    n_bars = sum(len(b[0]) for b in bars(plot.gantt(phys, sched).axes[0]).values())
    cells = sched.rows * sched.slots
    before = plt.get_fignums()
    plot.gantt(phys, sched, max_segments=n_bars, max_cells=cells)  # just inside both limits
    with pytest.raises(InputError, match=f"would draw {n_bars:,} bars") as err:
        plot.gantt(phys, sched, max_segments=n_bars - 1)  # just past
    assert err.value.field == "slots"  # the window's longer side
    assert f"the limit is {n_bars - 1:,} (max_segments)" in err.value.why
    assert "Narrow the window to about" in err.value.why
    with pytest.raises(InputError, match=f"would draw {cells - 19:,} cells") as err:
        plot.gantt(phys, sched, slots=(1, None), max_cells=cells - 20)
    assert err.value.field == "slots"
    with pytest.raises(InputError) as err:
        plot.gantt(phys, sched, slots=(0, 5), max_cells=5 * 19 - 1)  # 19 rows x 5 slots: narrow the rows
    assert err.value.field == "uavs" and "UAV rows or fewer slots" in err.value.why
    assert len(plt.get_fignums()) == len(before) + 1  # only the chart inside the limits was drawn
    with pytest.raises(InputError, match="max_segments: must be >= 1"):
        plot.gantt(phys, sched, max_segments=0)


def test_the_default_guard_refuses_a_long_dense_schedule_fast():
    # 8 rows x 400,001 slots of alternating moves and covers: 3.2 million bars.
    inst = uniform_instance(2, 400_000, 1e9, 1, 1, 0)
    kind = np.tile(np.array([COVER, MOVE], np.int8), (8, 200_001))[:, :400_001]
    src = np.where(kind == COVER, 1, 0).astype(np.int32)
    from uavmilp.schedule import Schedule

    sched = Schedule(kind, src, np.where(kind == MOVE, 2, 0), inst.name)
    with pytest.raises(InputError, match="3,200,008 bars") as err:
        plot.gantt(inst, sched)
    assert err.value.field == "slots" and plt.get_fignums() == []


def test_many_rows_keep_the_figure_and_the_image_bounded():
    inst = uniform_instance(2, 40, 6, 1, 1, 0)
    idle = np.zeros((5_000, 41), np.int8)
    from uavmilp.schedule import Schedule

    fig = plot.gantt(inst, Schedule(idle, idle, idle, inst.name))
    assert fig.get_figheight() <= 32 and bars(fig.axes[0])["idle"][2].sum() == 5_000 * 41
    image = np.asarray(fig.axes[1].get_images()[0].get_array())
    assert image.shape == (1_000, 41) and (image == 6).all()  # blocks of 5 rows, each its minimum
    fig.canvas.draw()
    ticks = [t.get_text() for t in fig.axes[0].get_yticklabels() if t.get_text()]
    assert len(ticks) >= 3 and all(0 <= int(t) < 5_000 for t in ticks)


# --------------------------------------------------------------------------- uavmilp plot


@pytest.fixture(scope="module")
def schedule_file(tmp_path_factory, paper_spares):
    from uavmilp import write_schedule

    path = tmp_path_factory.mktemp("plot") / "s.json"
    write_schedule(path, paper_spares[1])
    return path


def test_cli_draws_a_window(schedule_file, tmp_path, capsys):
    from uavmilp.cli import main

    out = tmp_path / "g.png"
    argv = ["plot", str(schedule_file), "--instance", str(ROOT / "instances" / "paper-4x4.json"), "-o", str(out)]
    assert main([*argv, "--slots", "40:100", "--uavs", "0,2-5,11"]) == 0
    assert out.stat().st_size > 0 and "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--slots", "100:40"], "--slots: the end must come after the start"),
        (["--slots", "0:195"], "--slots: is outside the schedule"),
        (["--slots", "forty"], "--slots: must be A:B"),
        (["--uavs", "0,19"], "--uavs: UAV 19 is not a row"),
        (["--uavs", "3-1"], "--uavs: the range 3-1 runs backwards"),
        (["--uavs", "0;1"], "--uavs: must be UAV rows"),
        (["--max-segments", "100"], "--slots: the Gantt chart would draw"),
        (["--slots", "0:3", "--max-segments", "20"], "--uavs: the Gantt chart would draw"),
        (["--max-segments", "0"], "--max-segments: must be >= 1"),
    ],
)
def test_cli_window_errors_exit_2_and_write_nothing(schedule_file, tmp_path, capsys, options, message):
    from uavmilp.cli import main

    out = tmp_path / "g.png"
    argv = ["plot", str(schedule_file), "--instance", str(ROOT / "instances" / "paper-4x4.json"), "-o", str(out)]
    assert main([*argv, *options]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("ext", ["svg", "pdf"])
def test_a_windowed_gantt_saves_as_vector_graphics(paper_spares, tmp_path, ext):
    phys, sched = paper_spares
    out = plot.save_figure(plot.gantt(phys, sched, slots=(40, 100), uavs=[0, 2, 11]), tmp_path / f"g.{ext}")
    assert out.read_bytes().startswith(b"%PDF" if ext == "pdf" else b"<?xml")


def test_cli_window_options_apply_to_schedule_plots_only(tmp_path, capsys):
    from uavmilp.cli import main

    out = tmp_path / "f.png"
    assert main(["plot", str(PAPER / "results" / "fig4.csv"), "-o", str(out), "--slots", "0:5"]) == 2
    assert "--slots: applies to a schedule plot" in capsys.readouterr().err and not out.exists()


def test_cli_help_states_the_default_bar_limit(capsys):
    from uavmilp.cli import main

    assert main(["plot", "--help"]) == 0
    assert f"{plot.GANTT_MAX_SEGMENTS:,}" in " ".join(capsys.readouterr().out.split())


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
        "spares (verified)",
        "cycles-opt (verified)",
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
    assert legend_texts(ax) == ["SM", "CLE", "spares", "cycles-opt", "MILP"]  # the methods registry's order
    assert_legend_outside(ax)
    heights = {
        (fam, method): bar.get_height()
        for method, container in zip(["sm", "cle", "spares", "cycles-opt", "milp"], ax.containers)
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
    assert legend_texts(ax) == ["SM", "CLE", "spares", "cycles-opt", "MILP"]


def test_results_with_nothing_verified_are_an_input_error():
    df = paper_results("fig4").assign(verified=False)
    with pytest.raises(InputError, match="no verified runs"):
        plot.results_figure(df)
    with pytest.raises(InputError, match="no column 'verified'"):
        plot.gap_figure(df.drop(columns="verified"))


def test_an_unknown_method_and_an_unknown_swept_column_still_plot():
    df = pd.DataFrame(
        {
            "sweep": "new-sweep",
            "param": "hover_power_w",
            "value": [100, 100, 200, 200],
            "method": ["sortie", "cle", "sortie", "cle"],
            "uavs": [5, 6, 6, 7],
            "subareas": 4,
            "bound": [5, 5, 6, 6],
            "verified": True,
        }
    )
    df["additional_uavs"] = df["uavs"] - df["subareas"]
    ax = plot.results_figure(df).axes[0]
    assert ax.get_xlabel() == "hover power (W)"
    assert ax.get_title() == "Additional UAVs vs hover power"
    assert legend_texts(ax) == ["CLE (verified)", "sortie (verified)", "proven lower bound"]
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert lines["sortie (verified)"].get_ydata().tolist() == [1.0, 2.0]
    # The new method takes a style no registered method has.
    registered = plot.results_figure(paper_results("fig4")).axes[0].get_lines()
    assert lines["sortie (verified)"].get_color() not in {line.get_color() for line in registered}
    gap_ax = plot.gap_figure(df.assign(instance="x-1", time_s=1.0)).axes[0]
    assert legend_texts(gap_ax) == ["CLE", "sortie"]
