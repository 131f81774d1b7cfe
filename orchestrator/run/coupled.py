"""A coupled run: the gas and the DEM built as the coupler's ports, then the coupler's loop.

This is where the coupled run is put together: the mesh and the cadence made once, a restart
prepared from the last checkpoint (the gas's forcing set in the time directory it continues from),
sandFoam's client and the DEM's particle port on the exchange place of this run, and
``orchestrator.coupling.coupler.couple`` run between them.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, Optional

from ..coupling.coupler import CoupledResult, CouplerState, couple
from ..coupling.ports import GasPort, ParticlePort
from ..dem.registry import make_peer
from ..gas.case import case_options
from ..gas.foam_case import FoamCase
from ..gas.forcing import set_forcing
from ..inputs.mesh import block_mesh
from ..gas.solver import GasSolver
from ..rundir import checkpoint
from ..rundir.cadence import Cadence
from ..rundir.exchange_place import place_for
from ..scene import Scene


def run_coupled(
    scene: Scene,
    run_dir: Path,
    dem: str = "liggghts",
    progress: Optional[Callable[[int, int], None]] = None,
    live: Optional[dict] = None,
    max_fluid_steps: Optional[int] = None,
    restart: bool = False,
    *,
    gas: Optional[GasPort] = None,
    peer: Optional[ParticlePort] = None,
    dem_ranks: int = 1,
    gas_ranks: int = 1,
) -> CoupledResult:
    """Run the coupled scene in ``run_dir``; with ``restart`` continue from its last checkpoint.

    ``gas`` and ``peer`` default to sandFoam and the DEM named by ``dem`` (on ``dem_ranks`` MPI
    ranks, sandFoam on ``gas_ranks``); tests and benchmarks may pass their own ports.
    """
    t_start = time.perf_counter()
    mesh = block_mesh(scene)
    cadence = Cadence.fluid(scene, max_fluid_steps)
    state = CouplerState.fresh(mesh.n_cells)
    restore = None
    place = place_for(run_dir)
    try:
        if restart:
            restore, info = checkpoint.prepare_restart(run_dir, scene, dem, FoamCase(GasSolver.case_dir(run_dir)))
            state = CouplerState.load(restore, info.step)
            options = case_options(scene, start_time=info.gas_time)
            set_forcing(GasSolver.case_dir(run_dir) / info.gas_time, scene, options)
            if gas is None:
                gas = GasSolver(scene, options=options, exchange_dir=place.gas, ranks=gas_ranks)
        if gas is None:
            gas = GasSolver(scene, exchange_dir=place.gas, ranks=gas_ranks)
        if peer is None:
            peer = make_peer(dem, scene, run_dir, mesh, exchange_dir=place.dem, ranks=dem_ranks)
        return couple(scene, run_dir, mesh, gas, peer, dem=dem, cadence=cadence, state=state, restore=restore,
                      progress=progress, live=live, t_start=t_start)
    finally:
        place.release()
