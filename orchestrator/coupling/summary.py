"""What a coupled run adds to ``summary.json``: transport rate, exchange balance, timing."""

from __future__ import annotations

import numpy as np

from ..rundir import RunDir
from ..scene import Scene
from .coupler import CoupledResult


def coupled_summary(scene: Scene, r: CoupledResult) -> dict:
    t, q = r.transport[:, 0], r.transport[:, 1]
    late = t >= 0.5 * t[-1]
    tm = r.timing
    loop = tm.prepare_s + tm.gas_s + tm.dem_s
    return {
        "fluid_steps": r.fluid_steps,
        "transport_rate_final_kg_m_s": float(q[-1]),
        "transport_rate_mean_second_half_kg_m_s": float(q[late].mean()),
        "max_momentum_imbalance": r.max_momentum_imbalance,
        "cells_at_alpha_min_max": r.bounded_cells_max,
        "time_startup_s": tm.startup_s,
        "time_gas_steps_s": tm.gas_s,
        "time_dem_steps_s": tm.dem_s,
        "time_coupler_exchange_s": tm.prepare_s,
        "coupler_fraction_of_loop": tm.prepare_s / loop if loop else float("nan"),
        "exchange_timing": tm.extra,
        "top_shear_stress_pa": scene.gas.shear_stress_pa,
        "transport_file": RunDir.TRANSPORT_CSV,
        "q_samples": int(len(q)),
        "q_std_second_half_kg_m_s": float(np.std(q[late])),
        "watchdog": r.watchdog.as_dict() if getattr(r, "watchdog", None) is not None else None,
    }
