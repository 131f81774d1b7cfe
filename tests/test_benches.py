"""The benchmarks' own parsing: they must keep reading what the solvers and the deck write."""

from __future__ import annotations

from orchestrator.bench import dem_step
from orchestrator.bench.gas_tolerance import log_counts
from orchestrator.bench.neighbour_bins import BINSIZE, scene_and_state
from orchestrator.dem.liggghts.deck import render_deck
from orchestrator.scene import load_scene

LOG = """Time = 0.20002

PIMPLE: iteration 1
DILUPBiCGStab:  Solving for Ux, Initial residual = 0.0007, Final residual = 1.9e-10, No Iterations 3
GAMG:  Solving for p, Initial residual = 0.65, Final residual = 0.0051, No Iterations 3
GAMG:  Solving for p, Initial residual = 0.066, Final residual = 9.1e-09, No Iterations 29
continuity error: sum local = 1.25e-11
ExecutionTime = 18.84 s  ClockTime = 73 s

Time = 0.20004

PIMPLE: iteration 1
GAMG:  Solving for p, Initial residual = 0.70, Final residual = 0.0047, No Iterations 4
GAMG:  Solving for p, Initial residual = 0.064, Final residual = 8.9e-09, No Iterations 31
continuity error: sum local = 7e-12
ExecutionTime = 19.86 s  ClockTime = 77 s
"""


def test_gas_tolerance_bench_reads_the_last_corrector_of_each_step():
    iterations, continuity = log_counts("header\n" + LOG)
    assert iterations == [29, 31]
    assert continuity == [1.25e-11, 7e-12]


def test_neighbour_bin_bench_finds_the_bin_line_it_removes():
    scene, state = scene_and_state(10, 20, 26.5)
    deck = render_deck(scene)
    assert len(BINSIZE.findall(deck)) == 1
    assert "binsize" not in BINSIZE.sub(r"\1", deck)
    assert state.count == scene.particles.count and state.position_m[:, 1].max() <= 0.3


def test_dem_step_bench_steps_the_same_grains_in_chunks_and_with_the_drag_fix():
    """Variants 1-3 of the DEM-step bench differ in how LIGGGHTS is stepped, not in what it
    computes: they must end in the same state, or their times would not compare."""
    scene = load_scene("cases/quickstart")
    timings = dem_step.bench(scene, steps=20, rounds=1)
    ends = {v: ts[0].mean_position_m for v, ts in timings.items()}
    assert ends["chunks"] == ends["one run"] == ends["drag fix"]
    assert all(ts[0].solve_wall_s > 0 and ts[0].solve_cpu_s > 0 for ts in timings.values())
    # the particle side ran: its drag (still air) moved the grains off the others' path (a
    # comparison of its time with the chunks' loop overhead flaked on a loaded machine)
    assert timings["particle side"][0].side_wall_s > 0 and ends["particle side"] != ends["chunks"]
    assert "the same grains' end state as one run (mean position to the bit): chunks yes, drag fix yes" in \
        "\n".join(dem_step.table("quickstart", 20, timings))
