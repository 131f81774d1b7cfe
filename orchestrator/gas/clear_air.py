"""A gas-only run: the air alone over the bottom wall, marched to its steady state, and what
it shows against the closed forms of a constant-stress layer.

With a constant top stress tau, no pressure gradient and no grains, the steady total stress
is tau at every height, and over a smooth wall the velocity follows the log law
U = (u*/kappa) ln(y/y0), with the kappa of the closure (sqrt((C2 - C1) sigmaEps sqrt(Cmu)) =
0.433 for the standard k-epsilon constants). The run starts from that log law 20 % low
(y0 = nu/(9 u*), the smooth-wall value), so that the solver must get there itself.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import SetupError
from ..scene import Scene
from .case import SolverControls, case_options
from .closure import K_EPSILON_CLOSURES, KEpsilonCoeffs, is_turbulent, log_law_kappa
from ..inputs.mesh import block_mesh
from .solver import GasSolver

START_FRACTION = 0.8
"""the start is the log law times this: the solver must reach the steady state itself"""
FIT_RANGE = (0.2, 0.9)
"""the log-law slope is fitted between these fractions of the height (away from the first
cells and the top)"""
PSEUDO_STEADY = SolverControls(n_outer=3, n_correctors=2, p_solver="PCG")
"""large time steps march these stiff problems to steady state: outer correctors keep the
explicit parts stable; PCG, since an exactly 1D flow leaves p as round-off noise"""


def start_fields(scene: Scene) -> dict:
    gas = scene.gas
    mesh = block_mesh(scene)
    y = mesh.centres()[:, 1]
    u_star = gas.u_star_m_s
    fields: dict = {}
    if not is_turbulent(gas.turbulence) or u_star <= 0:
        return fields
    kappa = log_law_kappa(gas.turbulence)
    nu = gas.viscosity_pa_s / gas.density_kg_m3
    u = np.zeros((mesh.n_cells, 3))
    u[:, 0] = START_FRACTION * u_star / kappa * np.log(y / (nu / (9.0 * u_star)))
    fields["U"] = u
    if gas.turbulence in K_EPSILON_CLOSURES:
        fields["k"] = np.full(mesh.n_cells, u_star**2 / np.sqrt(KEpsilonCoeffs().Cmu))
        fields["epsilon"] = u_star**3 / (kappa * y)
    return fields


def run_clear_air(scene: Scene, run_dir: Path, ranks: int = 1) -> dict:
    """Run the gas of a scene without [coupling] on ``ranks`` MPI ranks; returns the summary
    (see module docstring)."""
    gas = scene.gas
    if gas.time_step_s is None:
        raise SetupError(
            f"scene {scene.name} has [gas] but no [coupling]: a gas-only run needs gas.time_step_s"
            " (the gas's time step, s); add [coupling] to run particles in the gas"
        )
    opts = case_options(scene, "standalone", delta_t=gas.time_step_s, end_time=scene.time.duration_s,
                        write_interval=scene.output.particles_interval_s, log_interval=100, solver=PSEUDO_STEADY)
    solver = GasSolver(scene, options=opts, fields=start_fields(scene), ranks=ranks)
    t0 = time.perf_counter()
    solver.write_input(run_dir)
    solver.execute(run_dir)
    wall = time.perf_counter() - t0
    res = solver.read_results(run_dir)
    if len(res.times) < 2:
        raise SetupError(f"{run_dir}: the gas-only run wrote one time only; lower output.particles_interval_s")
    prev = solver.read_results(run_dir, res.times[-2])
    mesh = res.mesh
    u, u_prev = mesh.by_rows(res.U[:, 0]), mesh.by_rows(prev.U[:, 0])
    change = float(np.abs(u - u_prev).max() / max(np.abs(u).max(), 1e-300))
    _, stress = res.shear_stress(gas.density_kg_m3)
    tau = gas.shear_stress_pa
    out = {
        "scene": scene.name,
        "gas_only": True,
        "closure": gas.turbulence,
        "simulated_time_s": res.time,
        "wall_time_s": wall,
        "profile_change_last_interval": change,
        "top_shear_stress_pa": tau,
        "stress_min_pa": float(stress.min()),
        "stress_max_pa": float(stress.max()),
        "stress_max_deviation": float(np.abs(stress / tau - 1).max()) if tau > 0 else float("nan"),
    }
    kappa = log_law_kappa(gas.turbulence)
    if kappa is not None and tau > 0:
        y = mesh.y_centres
        h = scene.domain.height_y_m
        sel = (y > FIT_RANGE[0] * h) & (y < FIT_RANGE[1] * h)
        slope = float(np.polyfit(np.log(y[sel]), u[sel], 1)[0])
        out.update(kappa=kappa, log_slope_m_s=slope, u_star_fit_m_s=kappa * slope, u_star_m_s=gas.u_star_m_s)
    return out


def clear_air_lines(s: dict) -> list[str]:
    lines = [
        f"scene {s['scene']}: the gas alone ({s['closure']}), {s['simulated_time_s']:.4g} s simulated in"
        f" {s['wall_time_s']:.1f} s wall time; the profile changed by {s['profile_change_last_interval']:.1e}"
        " (relative) over the last output interval",
        f"total stress {s['stress_min_pa']:.4g} to {s['stress_max_pa']:.4g} Pa against the imposed"
        f" {s['top_shear_stress_pa']:.4g} Pa (largest deviation {100 * s['stress_max_deviation']:.2g} %)",
    ]
    if "u_star_fit_m_s" in s:
        lines.append(
            f"log law: slope dU/d(ln y) = {s['log_slope_m_s']:.4g} m/s, u* = kappa x slope = {s['u_star_fit_m_s']:.4g}"
            f" m/s with the closure's kappa {s['kappa']:.4g} (imposed {s['u_star_m_s']:.4g} m/s)"
        )
    return lines
