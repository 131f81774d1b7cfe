"""The short summary of a finished run: ``summary.json`` (dry and coupled) and a few printed lines."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..stats.bed import measure_bed
from ..coupling.rest import REST_Q_KG_M_S
from ..gas.clear_air import clear_air_lines
from ..dem.base import DemResult
from ..output.contacts import read_contacts
from ..output.particles import read_particles
from ..scene.model import FROZEN_TYPE
from ..stats.collisions import without_fixed_pairs
from ..rundir.layout import RunDir, write_atomic
from ..scene import Scene

if TYPE_CHECKING:
    from ..coupling.coupler import CoupledResult


def summarise(scene: Scene, result: DemResult, wall_time_s: float) -> dict:
    step, path = result.snapshots[-1]
    frame = read_particles(path, step)
    speed = np.linalg.norm(frame.velocity_m_s, axis=1)
    ke = 0.5 * float(np.sum(frame.mass_kg * speed**2))
    out: dict = {
        "scene": scene.name,
        "solver": result.solver,
        "steps": result.steps,
        "simulated_time_s": result.steps * scene.time.dem_dt_s,
        "wall_time_s": wall_time_s,
        "particles_start": result.particle_count_start,
        "particles_end": result.particle_count_end,
        "particles_lost": result.particle_count_start - result.particle_count_end,
        "snapshots": len(result.snapshots),
        "final_kinetic_energy_j": ke,
        "final_max_speed_m_s": float(speed.max()) if speed.size else 0.0,
        "particle_mass_kg_min": float(frame.mass_kg.min()),
        "particle_mass_kg_max": float(frame.mass_kg.max()),
    }
    if scene.gravity is not None and frame.count > 20:
        out.update(measure_bed(scene, frame).as_dict())
    if result.contact_snapshots:
        cstep, cpath = result.contact_snapshots[-1]
        fixed = frame.id[frame.types == FROZEN_TYPE]
        contacts = without_fixed_pairs(read_contacts(cpath), fixed)
        out["final_contacts"] = contacts.count
        out["final_coordination_number"] = coordination_number(contacts.count, frame.count - fixed.size,
                                                               contacts_with_fixed(contacts, fixed))
    out.update(result.extra)
    return out


def contacts_with_fixed(contacts, fixed_ids: np.ndarray) -> int:
    """How many of ``contacts`` touch a fixed (frozen) grain: each counts once, for its mobile grain."""
    if fixed_ids.size == 0 or contacts.count == 0:
        return 0
    return int(np.count_nonzero(np.isin(contacts.id1, fixed_ids) | np.isin(contacts.id2, fixed_ids)))


def coordination_number(contacts: int, mobile: int, with_fixed: int = 0) -> float:
    """Contacts per mobile grain: a contact between two mobile grains counts for both, one with a
    fixed grain for its mobile one; contacts inside the fixed layer are left out by the caller."""
    return (2.0 * (contacts - with_fixed) + with_fixed) / max(mobile, 1)


def coupled_summary(scene: Scene, r: CoupledResult) -> dict:
    """What a coupled run adds: transport rate, exchange balance, where the time went."""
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
        "ended_at_rest_s": r.fluid_steps * scene.coupling.fluid_dt_s if r.at_rest_from_s is not None else None,
        "at_rest_from_s": r.at_rest_from_s,
    }


def write_summary(run_dir: Path, summary: dict) -> None:
    write_atomic(RunDir(run_dir).summary_json, json.dumps(summary, indent=2) + "\n")


def summary_lines(summary: dict) -> list[str]:
    if summary.get("gas_only"):
        return clear_air_lines(summary)
    lines = [
        f"scene {summary['scene']} with {summary['solver']}: {summary['steps']} steps,"
        f" {summary['simulated_time_s']:.4g} s simulated in {summary['wall_time_s']:.1f} s wall time",
        f"particles: {summary['particles_start']} at start, {summary['particles_end']} at end"
        f" ({summary['particles_lost']} lost)",
        f"final kinetic energy {summary['final_kinetic_energy_j']:.3e} J,"
        f" max speed {summary['final_max_speed_m_s']:.3g} m/s",
    ]
    if "bed_surface_height_m" in summary:
        pf = summary["packing_fraction_volume"]
        area = summary.get("packing_fraction_area_2d")
        extra = f", area fraction {area:.3f}" if area is not None else ""
        lines.append(
            f"bed: surface at {summary['bed_surface_height_m'] * 1e3:.2f} mm, packing fraction {pf:.3f}{extra}"
        )
    if "fluid_steps" in summary:
        lines.append(
            f"gas: {summary['fluid_steps']} fluid steps; transport rate Q = {summary['transport_rate_final_kg_m_s']:.4g}"
            f" kg/m/s at the end, {summary['transport_rate_mean_second_half_kg_m_s']:.4g} on average over the"
            f" second half (transport.csv); momentum exchange balanced to {summary['max_momentum_imbalance']:.1e}"
        )
    if summary.get("ended_at_rest_s") is not None:
        lines.append(f"ended early at t = {summary['ended_at_rest_s']:.4g} s: the bed at rest from"
                     f" {summary['at_rest_from_s']:.4g} s (|Q| < {REST_Q_KG_M_S:g} kg/m/s; coupling.stop_at_rest_s)")
    for key in ("saltation_line", "wind_line"):
        if key in summary:
            lines.append(summary[key])
    if "final_contacts" in summary:
        lines.append(
            f"contacts: {summary['final_contacts']} (coordination number"
            f" {summary['final_coordination_number']:.2f} per mobile grain)"
        )
    return lines
