"""The coupler's loop with light stand-ins for sandFoam and the DEM: no solver runs.

The stand-in gas holds a uniform wind; the stand-in DEM moves its grains by the drag it is
handed. The real solvers are exercised by tests/coupling/test_coupled_runs.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.rundir.cadence import Cadence
from orchestrator.coupling.local import LocalParticles
from orchestrator.run.coupled import run_coupled
from orchestrator.errors import SolverFailed
from orchestrator.inputs.mesh import block_mesh
from orchestrator.gas.solver import ExchangeTiming, GasState
from orchestrator.initial.placement import initial_state
from orchestrator.rundir.layout import RunDir
from orchestrator.scene import scene_from_dict
from orchestrator.stability.cases import coupled_bed

WIND_M_S = 2.0


class FakeGas:
    """A gas that never changes: U = (WIND_M_S, 0, 0) in every cell."""

    pid = None
    running = False
    exchange_path = None

    def __init__(self, scene, run_dir: Path):
        self.n = block_mesh(scene).n_cells
        self.log_file = Path(run_dir) / "log.fake-gas"
        self.case = RunDir(run_dir).gas
        self.timing = ExchangeTiming()
        self.received: list[int] = []
        self.stopped = False

    def _state(self, step: int) -> GasState:
        z = np.zeros(self.n)
        u = np.zeros((self.n, 3))
        u[:, 0] = WIND_M_S
        return GasState(step, 0.0, u, z, z + 1e-5, z, z, False)

    def write_input(self, run_dir: Path) -> None:
        self.log_file.write_text("")

    def execute(self, run_dir: Path, *, coupler_pid=None, first_step: int = 0) -> GasState:
        return self._state(first_step)

    def step(self, alpha, ksl, source) -> GasState:
        self.received.append(len(self.received) + 1)
        return self._state(len(self.received))

    def send(self, step: int, alpha, ksl, source) -> None:
        self.received.append(step)

    def receive(self, step: int) -> GasState:
        return self._state(step)

    def stop(self, timeout_s: float = 60.0) -> int:
        self.stopped = True
        return 0

    def kill(self) -> None:
        pass


class FakePeer:
    """Grains that feel only the drag: v += F dt_f / m, x += v dt_f."""

    name = "fake"
    label = "fake DEM"
    pid = None

    def __init__(self, scene, run_dir: Path, fail_at: int | None = None):
        self.scene, self.run_dir, self.fail_at = scene, Path(run_dir), fail_at
        self.log_file = RunDir(run_dir).log(self.name)
        self.timing = {"write_s": 0.0, "wait_s": 0.0, "read_s": 0.0}
        self.stop_timeouts: list[float] = []
        self.closed = False

    def write_input(self) -> None:
        pass

    def start(self, first_step=0, last_step=None, checkpoint_every=0, restore=None):
        s = initial_state(self.scene)
        self.x, self.v = s.position_m.copy(), s.velocity_m_s.copy()
        return np.arange(1, s.count + 1), self.x, self.v

    def send(self, step: int, force) -> None:
        self.pending = (step, force)

    def receive(self, step: int):
        sent, force = self.pending
        assert sent == step
        return self.advance(step, force)

    def advance(self, step: int, force):
        if step == self.fail_at:
            raise SolverFailed(self.label, f"stand-in failure at fluid step {step}", run_dir=self.run_dir)
        dt = self.scene.coupling.fluid_dt_s
        self.v = self.v + force * dt / self.scene.particles.mass_kg
        self.x = self.x + self.v * dt
        return self.x, self.v

    def save_checkpoint(self, step: int, directory: Path) -> None:
        raise AssertionError("no checkpoint in a run cut short")

    def stop(self, timeout_s: float = 30.0) -> None:
        self.stop_timeouts.append(timeout_s)

    def close(self) -> None:
        self.closed = True


def _scene(schedule: str = "sequential"):
    data = coupled_bed("fake-loop", 0.5, duration=0.002)
    data["coupling"]["schedule"] = schedule
    return scene_from_dict(data)


@pytest.mark.parametrize("schedule", ["sequential", "concurrent"])
def test_loop_runs_every_fluid_step_with_fakes(tmp_path, schedule):
    scene = _scene(schedule)
    gas, peer = FakeGas(scene, tmp_path), FakePeer(scene, tmp_path)
    res = run_coupled(scene, tmp_path, dem="fake", max_fluid_steps=6, gas=gas, peer=LocalParticles(peer, scene, block_mesh(scene)))
    assert res.fluid_steps == 6 and gas.received == [1, 2, 3, 4, 5, 6]
    assert gas.stopped and peer.closed and peer.stop_timeouts == [30.0]
    assert res.max_momentum_imbalance < 1e-12
    # the wind pushes the grains downstream: Q grows from zero
    assert res.transport[0, 1] == 0.0 and res.transport[-1, 1] > 0.0
    rd = RunDir(tmp_path)
    assert rd.transport_csv.read_text().splitlines()[0] == "time_s,transport_rate_kg_m_s"
    assert not rd.pids_json.exists() and not rd.failure_txt.exists()


def test_a_failing_peer_leaves_failure_txt_and_stops_the_gas(tmp_path):
    scene = _scene()
    gas, peer = FakeGas(scene, tmp_path), FakePeer(scene, tmp_path, fail_at=3)
    with pytest.raises(SolverFailed, match="stand-in failure at fluid step 3"):
        run_coupled(scene, tmp_path, dem="fake", max_fluid_steps=6, gas=gas, peer=LocalParticles(peer, scene, block_mesh(scene)))
    rd = RunDir(tmp_path)
    assert rd.failure_txt.read_text().startswith("stopped at fluid step 3 (t = ")
    assert gas.stopped is False  # its process is not running: nothing to ask
    assert peer.stop_timeouts == [5.0] and peer.closed and not rd.pids_json.exists()
    rows = rd.transport_csv.read_text().splitlines()
    assert len(rows) >= 2  # the header and the initial sample at least


def test_cadence_of_a_scene():
    scene = _scene()
    c = Cadence.fluid(scene)
    assert c.last == scene.fluid_steps == 100 and c.dem_steps == 10
    assert c.checkpoints(c.last) and not c.checkpoints(c.last - 1)
    assert not Cadence.fluid(scene, max_fluid_steps=5).checkpoints(5)
    assert c.samples(c.last) and c.outputs(c.output_every)


class StillGas(FakeGas):
    """No wind at all: grains that start at rest stay at rest."""

    def _state(self, step: int) -> GasState:
        state = super()._state(step)
        state.U[:] = 0.0
        return state


def test_a_run_at_rest_ends_early_when_asked(tmp_path):
    from orchestrator.coupling.rest import REST_Q_KG_M_S, RestWatch
    from orchestrator.run.summary import coupled_summary, summary_lines

    data = coupled_bed("fake-rest", 0.5, duration=0.002)
    data["coupling"]["stop_at_rest_s"] = 0.0005
    scene = scene_from_dict(data)
    gas, peer = StillGas(scene, tmp_path), FakePeer(scene, tmp_path)
    res = run_coupled(scene, tmp_path, dem="fake", gas=gas, peer=LocalParticles(peer, scene, block_mesh(scene)))
    q_every = Cadence.fluid(scene).thermo_every * scene.coupling.fluid_dt_s
    # at rest from the first sample after t = 0; ended at the first sample 0.5 ms later
    assert res.at_rest_from_s == pytest.approx(q_every)
    assert res.fluid_steps * scene.coupling.fluid_dt_s == pytest.approx(q_every + 0.0005, abs=q_every)
    assert res.fluid_steps < scene.fluid_steps and gas.stopped and peer.stop_timeouts == [30.0]
    assert not RunDir(tmp_path).failure_txt.exists()
    summary = coupled_summary(scene, res)
    summary.update(simulated_time_s=0.0, fluid_steps=res.fluid_steps, max_momentum_imbalance=0.0,
                   scene="fake-rest", solver="fake", steps=0, wall_time_s=0.0, particles_start=1,
                   particles_end=1, particles_lost=0, final_kinetic_energy_j=0.0, final_max_speed_m_s=0.0)
    assert any(line.startswith("ended early at t = ") for line in summary_lines(summary))
    # without the setting the same still bed runs to the end
    (tmp_path / "full").mkdir()
    res_full = run_coupled(scene_from_dict({**data, "coupling": {**data["coupling"], "stop_at_rest_s": None}}),
                           tmp_path / "full", dem="fake", max_fluid_steps=scene.fluid_steps,
                           gas=StillGas(scene, tmp_path / "full"), peer=LocalParticles(FakePeer(scene, tmp_path / "full"), scene, block_mesh(scene)))
    assert res_full.fluid_steps == scene.fluid_steps and res_full.at_rest_from_s is None
    # moving again resets the rest; held grains are not at rest yet
    w = RestWatch(release_s=0.1, for_s=0.2)
    assert not w.sample(0.05, 0.0) and w.since_s is None
    assert not w.sample(0.2, 0.5 * REST_Q_KG_M_S) and w.since_s == 0.2
    assert not w.sample(0.3, 2 * REST_Q_KG_M_S) and w.since_s is None
    assert not w.sample(0.4, 0.0) and w.sample(0.6, 0.0)


def test_a_rest_that_began_before_a_checkpoint_counts_from_its_start():
    """A restart replays the run's Q samples: the rest is not counted again from the checkpoint."""
    from orchestrator.coupling.rest import REST_Q_KG_M_S, RestWatch

    rows = [(0.0, 1.0), (0.1, 0.3), (0.2, 0.1 * REST_Q_KG_M_S), (0.3, 0.0)]  # at rest from 0.2 s
    w = RestWatch(release_s=0.05, for_s=0.25)
    w.replay(rows)
    assert w.since_s == 0.2
    assert not w.sample(0.4, 0.0) and w.sample(0.45, 0.0)
    fresh = RestWatch(release_s=0.05, for_s=0.25)  # without the replay the rest would start at 0.4 s
    assert not fresh.sample(0.4, 0.0) and not fresh.sample(0.45, 0.0)
