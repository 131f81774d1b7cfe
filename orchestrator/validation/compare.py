"""Run LIGGGHTS and the reference DEM on one scene and compare what they measure.

``compare(scene_path, out_dir)`` runs both solvers (``out_dir/liggghts``,
``out_dir/reference``) and returns a :class:`CompareReport`; ``main`` prints it as a
table and returns 0 when every row passes. What is compared depends on the scene:

- two-particle collisions (``binary-collision``: Hertz 3D; ``hooke.toml``: linear 2D;
  ``oblique.toml``: Hertz 3D with sliding friction and spin): restitution, contact
  time and, with friction, the rebound spins; each against the other solver and
  against the closed form, within 0.5 %. Contact start and end come from free-flight
  snapshots by solving |r + v t| = d exactly (no time-step quantisation);
- one bouncing particle (``bounce``): impact times and apex heights of every complete
  flight, from free-flight snapshots (parabolas are exact for velocity Verlet);
- a settling bed (anything else with gravity and many particles): packing fraction,
  bed surface height and the contacts-per-height profile of the last snapshot, within
  their statistical uncertainty (the two runs are different realisations once chaos
  separates them).

Run as ``python -m orchestrator.validation.compare SCENE OUT_DIR``.
"""

from __future__ import annotations

import math
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np
from scipy.integrate import solve_ivp

from ..stats.bed import measure_bed
from ..scene.contact_theory import hertz_contact_time_s, hertz_damped_collision, hertz_effective_modulus, linear_contact_time_s, linear_restitution
from ..dem.reference.forces import contact_law
from ..dem.registry import make_solver
from ..output.contacts import read_contacts
from ..output.particles import ParticleFrame, iter_particles, read_particles
from ..initial.placement import particle_total
from ..rundir.layout import prepare_run_dir
from ..rundir.lock import RunLock
from ..scene import Scene, load_scene, resolve_scene_path
from ..scene.model import HertzContact

COLLISION_TOL = 0.005
SOLVER_AGREEMENT_TOL = 1e-6
"""Same laws, same integrator, same initial state: the two solvers agree to round-off."""


@dataclass
class ComparisonRow:
    quantity: str
    liggghts: Optional[float]
    reference: Optional[float]
    closed_form: Optional[float]
    difference: float
    tolerance: float
    unit: str = ""
    note: str = ""

    @property
    def passed(self) -> bool:
        return bool(np.isfinite(self.difference)) and self.difference <= self.tolerance


@dataclass
class CompareReport:
    scene: str
    kind: str
    rows: list[ComparisonRow] = field(default_factory=list)
    wall_time_s: dict = field(default_factory=dict)
    run_dirs: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return bool(self.rows) and all(r.passed for r in self.rows)


# ----------------------------------------------------------------- running
def run_solver(name: str, scene: Scene, run_dir: Path, **kwargs):
    """Run one solver on ``scene`` in a fresh ``run_dir``; returns (result, wall time)."""
    solver = make_solver(name, scene, **kwargs)
    run_dir = Path(run_dir)
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    solver.write_input(run_dir)
    wall = solver.execute(run_dir)
    return solver.read_results(run_dir), wall


def scene_kind(scene: Scene) -> str:
    n = scene.particles.count
    if n == 2 and scene.gravity is None:
        return "collision"
    if n == 1 and scene.gravity is not None:
        return "bounce"
    if scene.gravity is not None and n > 20:
        return "settling"
    return "unsupported"


def _rel(a: Optional[float], b: Optional[float]) -> float:
    if a is None or b is None:
        return 0.0
    scale = max(abs(a), abs(b))
    return abs(a - b) / scale if scale > 0 else 0.0


def _row(quantity, lig, ref, cf, tol_cf, unit="", note="", tol_solvers=None) -> list[ComparisonRow]:
    """Two rows' worth of checks folded in one: solvers vs each other and vs the closed form."""
    d_solvers = _rel(lig, ref)
    d_cf = max(_rel(lig, cf), _rel(ref, cf)) if cf is not None else 0.0
    tol_s = SOLVER_AGREEMENT_TOL if tol_solvers is None else tol_solvers
    # one row: the worse of the two normalised differences decides
    if cf is None:
        return [ComparisonRow(quantity, lig, ref, cf, d_solvers, tol_s, unit, note)]
    worst = max(d_solvers / tol_s, d_cf / tol_cf) * tol_cf
    return [ComparisonRow(quantity, lig, ref, cf, worst, tol_cf, unit,
                note or f"solvers differ by {d_solvers:.2e} (tol {tol_s:g})")]


# ------------------------------------------------------------- collisions
def _min_image(dx: np.ndarray, scene: Scene) -> np.ndarray:
    dom = scene.domain
    dx = dx.copy()
    if dom.periodic_x:
        L = dom.length_x_m
        dx[0] -= L * np.round(dx[0] / L)
    if dom.dimension == "3d" and dom.z_boundary == "periodic":
        L = scene.depth_m
        dx[2] -= L * np.round(dx[2] / L)
    return dx


def _touch_time(r: np.ndarray, v: np.ndarray, dist: float, first: bool) -> float:
    """Time tau at which |r + v tau| = dist: the first root ahead, or the last one behind."""
    a = float(v @ v)
    b = float(r @ v)
    c = float(r @ r) - dist * dist
    disc = max(b * b - a * c, 0.0)
    if first:
        return (-b - math.sqrt(disc)) / a
    return (-b + math.sqrt(disc)) / a


@dataclass(frozen=True)
class CollisionMeasure:
    restitution: float
    contact_time_s: float
    impact_speed_m_s: float
    spin_after_rad_s: np.ndarray  # (2, 3)
    spin_before_rad_s: np.ndarray  # (2, 3)
    normal_at_impact: np.ndarray
    slip_at_impact_m_s: np.ndarray


def measure_collision(frames: list[ParticleFrame], scene: Scene) -> CollisionMeasure:
    d = scene.particles.diameter_m
    dt = scene.time.dem_dt_s
    before = after = None
    for f in frames:
        r = _min_image(f.position_m[0] - f.position_m[1], scene)
        v = f.velocity_m_s[0] - f.velocity_m_s[1]
        free = np.linalg.norm(r) > d
        if free and r @ v < 0 and after is None:
            before = (f, r, v)
        elif free and r @ v > 0 and before is not None and after is None:
            after = (f, r, v)
    if before is None or after is None:
        raise ValueError("no complete collision in the snapshots (free flight before and after needed)")
    fb, rb, vb = before
    fa, ra, va = after
    t_start = fb.step * dt + _touch_time(rb, vb, d, first=True)
    t_end = fa.step * dt + _touch_time(ra, va, d, first=False)
    n_in = (rb + vb * (t_start - fb.step * dt)) / d
    n_out = (ra + va * (t_end - fa.step * dt)) / d
    vn_in = -float(vb @ n_in)
    vn_out = float(va @ n_out)
    R = 0.5 * d
    cr = R
    slip = (vb - (vb @ n_in) * n_in) + cr * np.cross(n_in, fb.angular_velocity_rad_s[0] + fb.angular_velocity_rad_s[1])
    return CollisionMeasure(
        restitution=vn_out / vn_in,
        contact_time_s=t_end - t_start,
        impact_speed_m_s=vn_in,
        spin_after_rad_s=fa.angular_velocity_rad_s.copy(),
        spin_before_rad_s=fb.angular_velocity_rad_s.copy(),
        normal_at_impact=n_in,
        slip_at_impact_m_s=slip,
    )


def normal_impact_integrals(scene: Scene, v_impact: float, wall: bool = False) -> dict:
    """Integrate the normal problem m* d'' = -Fn(d, d') of the scene's law.

    Returns the restitution, the contact time, int |Fn| dt and int |Fn| d dt (the lever
    of the tangential force is R - d/2), all to ~1e-9 relative.
    """
    law = contact_law(scene, wall=wall)
    m = law.meff

    def fn(x, u):  # x: overlap, u: d(overlap)/dt = -vn
        x = max(x, 0.0)
        if law.hertz:
            s = math.sqrt(law.reff * x)
            return law.kn_c * s * x + law.gn_c * math.sqrt(s) * u
        return law.kn * x + law.gn * u

    def rhs(_t, y):
        x, u, _a, _b = y
        f = fn(x, u)
        return [u, -f / m, abs(f), abs(f) * max(x, 0.0)]

    def leave(_t, y):
        return y[0]

    leave.terminal = True
    leave.direction = -1
    # time scale: the elastic contact time
    if law.hertz:
        y_eff = law.kn_c * 3.0 / 4.0
        t_scale = hertz_contact_time_s(m, law.reff, y_eff, v_impact, 1.0)
    else:
        t_scale = math.pi * math.sqrt(m / law.kn)
    sol = solve_ivp(rhs, (0.0, 20 * t_scale), [0.0, v_impact, 0.0, 0.0], events=leave, rtol=1e-11,
                    atol=[1e-12 * v_impact * t_scale, 1e-12 * v_impact, 1e-14, 1e-20],
                    first_step=1e-7 * t_scale, max_step=t_scale / 200)
    t_end = float(sol.t_events[0][0])
    y_end = sol.y_events[0][0]
    return {
        "restitution": -float(y_end[1]) / v_impact,
        "contact_time_s": t_end,
        "abs_impulse": float(y_end[2]),
        "abs_impulse_overlap": float(y_end[3]),
    }


def tangential_impact(scene: Scene, vn: float, slip: float, inertia: float, steps: int = 100_000) -> dict:
    """Spin change of an impact of two equal spheres under the deck's tangential law.

    Head-on geometry (fixed normal), one tangential direction: the slip ``q = vt + cr W``
    (W = the sum of the spins' components that drive the slip, cr = R - dn/2) is reduced
    by the tangential force, which is LIGGGHTS' history law in continuous time: the spring
    ``kt s`` with ``s' = q``, capped at ``mu |Fn|``; below the cap the damping ``gt q`` is
    added (after the Coulomb check, as in tangential_model_history.h, so early in the
    contact the force can exceed ``mu |Fn|``). Integrated with ``steps`` velocity-Verlet
    steps over the contact (about 100x finer than the solvers' step).
    Returns the spin change of each particle (rad/s, along en x slip) and the sliding-only
    value ``mu int |Fn| cr dt / I`` for reference.
    """
    law = contact_law(scene, wall=False)
    p = scene.particles
    m, R = p.mass_kg, p.radius_m
    mu = law.friction
    ode = normal_impact_integrals(scene, vn)
    h = ode["contact_time_s"] / steps

    def coeffs(x, u):
        x = max(x, 0.0)
        if law.hertz:
            sq = math.sqrt(law.reff * x)
            fn = law.kn_c * sq * x + law.gn_c * math.sqrt(sq) * u
            return fn, law.kt_c * sq, law.gt_c * math.sqrt(sq)
        return law.kn * x + law.gn * u, law.kt, law.gt

    x, u = 0.0, vn
    # the initial slip is carried by vt and big_w tracks the change of the spin sum; this
    # neglects the slip change (dcr/dt) W from the lever shortening (< 2 % of the slip here)
    vt, big_w = slip, 0.0
    s = 0.0
    ang = 0.0  # int cr Ft dt
    fn, kt, gt = coeffs(x, u)
    ft = 0.0
    t = 0.0
    while True:
        # half kick with the force of the last evaluation
        u -= 0.5 * h * fn / law.meff
        vt -= 0.5 * h * 2.0 * ft / m
        big_w -= 0.5 * h * 2.0 * (R - 0.5 * max(x, 0.0)) * ft / inertia
        x += h * u
        t += h
        if x <= 0.0 and t > 0.5 * ode["contact_time_s"]:
            break
        cr = R - 0.5 * x
        q = vt + cr * big_w
        fn, kt, gt = coeffs(x, u)
        s += q * h
        if kt * abs(s) > mu * abs(fn):
            s = math.copysign(mu * abs(fn) / kt, s)
            ft = kt * s
        else:
            ft = kt * s + gt * q
        ang += cr * ft * h
        u -= 0.5 * h * fn / law.meff
        vt -= 0.5 * h * 2.0 * ft / m
        big_w -= 0.5 * h * 2.0 * cr * ft / inertia
    sliding_only = mu * (R * ode["abs_impulse"] - 0.5 * ode["abs_impulse_overlap"]) / inertia
    return {"spin_change_rad_s": ang / inertia, "sliding_only_rad_s": sliding_only,
            "slip_after_m_s": vt + R * big_w}


def collision_closed_form(scene: Scene, v_impact: float) -> tuple[float, float]:
    """(restitution, contact time) from orchestrator.scene.contact_theory."""
    c = scene.contact
    p = scene.particles
    m, r = p.mass_kg, p.radius_m
    if isinstance(c, HertzContact):
        y_pair = hertz_effective_modulus(c.youngs_modulus_pa, c.poisson_ratio)
        return hertz_damped_collision(c.restitution)[0], hertz_contact_time_s(m / 2, r / 2, y_pair, v_impact,
                                                                               c.restitution)
    return linear_restitution(c.kn_n_m, c.gamman_kg_s, m / 2), linear_contact_time_s(c.kn_n_m, c.gamman_kg_s, m / 2)


def compare_collision(scene: Scene, frames: dict[str, list[ParticleFrame]], report: CompareReport) -> None:
    meas = {k: measure_collision(v, scene) for k, v in frames.items()}
    L, R = meas["liggghts"], meas["reference"]
    v_in = R.impact_speed_m_s
    e_cf, tc_cf = collision_closed_form(scene, v_in)
    ode = normal_impact_integrals(scene, v_in)
    report.rows += _row("restitution", L.restitution, R.restitution, e_cf, COLLISION_TOL,
                        note=f"ODE of the law: {ode['restitution']:.6f}")
    report.rows += _row("contact time", L.contact_time_s, R.contact_time_s, tc_cf, COLLISION_TOL, "s",
                        note=f"ODE of the law: {ode['contact_time_s']:.6e} s")
    report.rows += _row("impact speed (normal)", L.impact_speed_m_s, R.impact_speed_m_s, None, 0.0, "m/s")
    if scene.contact.friction > 0 and np.linalg.norm(R.slip_at_impact_m_s) > 0:
        p = scene.particles
        inertia = p.inertia_kg_m2
        slip = R.slip_at_impact_m_s
        shat = slip / np.linalg.norm(slip)
        axis_vec = np.cross(R.normal_at_impact, shat)
        tan = tangential_impact(scene, v_in, float(np.linalg.norm(slip)), inertia)
        dw = tan["spin_change_rad_s"] * axis_vec
        sliding = tan["slip_after_m_s"] > 0
        report.notes.append(
            f"rebound spin closed form: the deck's tangential law integrated over a head-on contact"
            f" (100x finer step): spin change {tan['spin_change_rad_s']:.6g} rad/s; pure Coulomb sliding"
            f" mu int|Fn|(R - dn/2)dt / I would give {tan['sliding_only_rad_s']:.6g} rad/s (LIGGGHTS adds"
            f" the tangential damping while kt|s| < mu|Fn|, early in the contact)")
        if not sliding:
            report.notes.append("the slip reverses during the contact: sticking; the closed form is less certain")
        k = int(np.argmax(np.abs(dw)))
        axis = "xyz"[k]
        for i in range(2):
            cf = float(R.spin_before_rad_s[i, k] + dw[k]) if sliding else None
            report.rows += _row(f"rebound spin w{axis}, particle {i + 1}", float(L.spin_after_rad_s[i, k]),
                                float(R.spin_after_rad_s[i, k]), cf, COLLISION_TOL, "rad/s")


# ----------------------------------------------------------------- bounce
def bounce_flights(frames: list[ParticleFrame], scene: Scene) -> list[dict]:
    """Flights between wall contacts, each from its free-flight snapshots (exact parabolas)."""
    g = scene.gravity.acceleration_m_s2
    R = scene.particles.radius_m
    dt = scene.time.dem_dt_s
    flights: list[dict] = []
    for f in frames:
        y = float(f.position_m[0, 1])
        vy = float(f.velocity_m_s[0, 1])
        h = y - R
        if h <= 0:
            continue
        t = f.step * dt
        disc = vy * vy + 2 * g * h
        t_land = t + (vy + math.sqrt(disc)) / g
        t_lift = t + (vy - math.sqrt(disc)) / g
        apex = y + vy * vy / (2 * g)
        if flights and abs(flights[-1]["landing_s"] - t_land) < 1e-7:
            flights[-1]["samples"] += 1
            continue
        flights.append({"landing_s": t_land, "liftoff_s": t_lift, "apex_m": apex, "samples": 1,
                        "vx_m_s": float(f.velocity_m_s[0, 0]), "wz_rad_s": float(f.angular_velocity_rad_s[0, 2])})
    end = frames[-1].step * dt
    return [fl for fl in flights if fl["landing_s"] < end]


def compare_bounce(scene: Scene, frames: dict[str, list[ParticleFrame]], report: CompareReport) -> None:
    fl = {k: bounce_flights(v, scene) for k, v in frames.items()}
    L, R = fl["liggghts"], fl["reference"]
    n = min(len(L), len(R))
    if len(L) != len(R):
        report.rows.append(ComparisonRow("number of complete flights", len(L), len(R), None, 1.0, 0.0))
    e_cf = hertz_damped_collision(scene.contact.restitution)[0] if isinstance(scene.contact, HertzContact) else None
    h0 = R[0]["apex_m"] - scene.particles.radius_m if R else None
    for k in range(n):
        cf = None
        if e_cf is not None and k > 0:
            cf = scene.particles.radius_m + h0 * e_cf ** (2 * k)
        report.rows += _row(f"apex height, flight {k}", L[k]["apex_m"], R[k]["apex_m"], cf, 0.01, "m",
                            note="closed form: h0 e^(2k), gravity during contact neglected" if cf else "",
                            tol_solvers=1e-6)
    for k in range(n):
        report.rows += _row(f"impact time {k + 1}", L[k]["landing_s"], R[k]["landing_s"], None, 0.0, "s",
                            tol_solvers=1e-6)
    if n > 1:
        report.rows += _row("x velocity after impact 1", L[1]["vx_m_s"], R[1]["vx_m_s"], None, 0.0, "m/s",
                            tol_solvers=1e-4)
        report.rows += _row("spin after impact 1", L[1]["wz_rad_s"], R[1]["wz_rad_s"], None, 0.0, "rad/s",
                            tol_solvers=1e-4)


# --------------------------------------------------------------- settling
STRIPS = 4
"""x strips of the bed whose scatter estimates the per-height contact-count uncertainty."""


def _contacts_profile(scene: Scene, run_dir: Path, edges: np.ndarray):
    """Contacts per height bin of the last snapshot, and the variance of each bin's count.

    A settled monodisperse bed is layered, so its counts scatter more than Poisson: the
    variance is the larger of the Poisson one and the one the scatter between STRIPS
    equal x strips implies for their sum (STRIPS x the strips' sample variance).
    """
    from ..output.contacts import contact_files

    files = contact_files(run_dir)
    if not files:
        return None
    c = read_contacts(files[-1][1])
    mid_y = 0.5 * (c.position1_m[:, 1] + c.position2_m[:, 1])
    counts, _ = np.histogram(mid_y, bins=edges)
    strip = np.minimum((np.mod(c.position1_m[:, 0], scene.domain.length_x_m)
                        / scene.domain.length_x_m * STRIPS).astype(int), STRIPS - 1)
    per_strip = np.array([np.histogram(mid_y[strip == s], bins=edges)[0] for s in range(STRIPS)])
    var = np.maximum(counts, STRIPS * per_strip.var(axis=0, ddof=1))
    return counts, var


def compare_settling(scene: Scene, run_dirs: dict[str, Path], report: CompareReport) -> None:
    d = scene.particles.diameter_m
    beds, last = {}, {}
    for k, rd in run_dirs.items():
        from ..output.particles import particle_files

        step, path = particle_files(rd)[-1]
        frame = read_particles(path, step)
        last[k] = frame
        beds[k] = measure_bed(scene, frame)
    bl, br = beds["liggghts"], beds["reference"]
    nb_l = max(int(round((bl.surface_height_m - 3 * d) / d)), 1)
    nb_r = max(int(round((br.surface_height_m - 3 * d) / d)), 1)
    sig = math.sqrt(bl.packing_fraction_std**2 / nb_l + br.packing_fraction_std**2 / nb_r)
    diff = abs(bl.packing_fraction - br.packing_fraction)
    report.rows.append(ComparisonRow("packing fraction (slab volume)", bl.packing_fraction, br.packing_fraction, None,
                           diff, 3 * sig, "", f"3 sigma of the bulk-bin means, sigma = {sig:.2e}"))
    report.rows.append(ComparisonRow("bed surface height", bl.surface_height_m, br.surface_height_m, None,
                           abs(bl.surface_height_m - br.surface_height_m), 1.001 * d, "m",
                           "at most one bin (one diameter) apart: the profile's resolution"))
    counts_l = last["liggghts"].count
    counts_r = last["reference"].count
    n_all = particle_total(scene)
    report.rows.append(ComparisonRow("particles at the end", counts_l, counts_r, n_all,
                           float(max(abs(counts_l - counts_r), abs(counts_r - n_all))), 0.0))
    if scene.output.contacts:
        top = max(bl.surface_height_m, br.surface_height_m) + 2 * d
        edges = np.arange(0.0, top + d, d)
        pl = _contacts_profile(scene, run_dirs["liggghts"], edges)
        pr = _contacts_profile(scene, run_dirs["reference"], edges)
        if pl is not None and pr is not None:
            (cl, vl), (cr, vr) = pl, pr
            tot_l, tot_r = int(cl.sum()), int(cr.sum())
            s_tot = math.sqrt(vl.sum() + vr.sum())
            report.rows.append(ComparisonRow("contacts (total, last snapshot)", tot_l, tot_r, None, abs(tot_l - tot_r),
                                   3 * s_tot, "", "3 sigma (per-bin variances summed)"))
            var = np.maximum(vl + vr, 1.0)
            z = np.abs(cl - cr) / np.sqrt(var)
            chi2 = float(np.sum((cl - cr) ** 2 / var))
            chi2_poisson = float(np.sum((cl - cr) ** 2 / np.maximum(cl + cr, 1)))
            dof = int(np.count_nonzero(cl + cr))
            report.rows.append(ComparisonRow("contacts per height: chi2 / dof", None, None, None, chi2 / max(dof, 1),
                                   1.0 + 3.0 * math.sqrt(2.0 / max(dof, 1)), "",
                                   f"{dof} bins of one diameter, variance from {STRIPS} x strips or Poisson,"
                                   f" whichever is larger; worst bin {z.max():.2f} sigma;"
                                   f" Poisson alone: chi2/dof {chi2_poisson / max(dof, 1):.2f}"))


# ------------------------------------------------------------------- main
def compare(scene_path, out_dir) -> CompareReport:
    """Both solvers on the scene, in ``out_dir/<solver>`` (rewritten each time: ``out_dir`` is the
    comparison's, locked while it runs)."""
    path = resolve_scene_path(scene_path)
    scene = load_scene(path)
    kind = scene_kind(scene)
    report = CompareReport(scene=scene.name, kind=kind)
    if kind == "unsupported":
        report.notes.append("no comparison defined for this scene (need a collision, a bounce or a settling bed)")
        return report
    out_dir = prepare_run_dir(Path(out_dir))
    with RunLock(out_dir, "sandstorm compare"):
        _compare_in(scene, kind, out_dir, report)
    return report


def _compare_in(scene: Scene, kind: str, out_dir: Path, report: CompareReport) -> None:
    frames = {}
    for name in ("liggghts", "reference"):
        rd = out_dir / name
        t0 = time.perf_counter()
        run_solver(name, scene, rd)
        report.wall_time_s[name] = time.perf_counter() - t0
        report.run_dirs[name] = rd
        if kind != "settling":
            frames[name] = list(iter_particles(rd))
    if kind == "collision":
        compare_collision(scene, frames, report)
    elif kind == "bounce":
        compare_bounce(scene, frames, report)
    else:
        compare_settling(scene, report.run_dirs, report)


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return f"{x:.6g}"


def print_report(report: CompareReport) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{report.scene}: LIGGGHTS vs reference DEM ({report.kind})")
    for col in ("quantity", "LIGGGHTS", "reference", "closed form", "difference", "tolerance", "result"):
        table.add_column(col, justify="left" if col == "quantity" else "right")
    for r in report.rows:
        unit = f" [{r.unit}]" if r.unit else ""
        table.add_row(r.quantity + unit, _fmt(r.liggghts), _fmt(r.reference), _fmt(r.closed_form),
                      f"{r.difference:.3g}", f"{r.tolerance:.3g}",
                      "[green]PASS[/green]" if r.passed else "[red]FAIL[/red]")
    console = Console(width=max(Console().width, 150))
    console.print(table)
    for r in report.rows:
        if r.note:
            console.print(f"  {r.quantity}: {r.note}")
    for note in report.notes:
        console.print(f"note: {note}")
    walls = ", ".join(f"{k} {v:.1f} s" for k, v in report.wall_time_s.items())
    console.print(f"wall time: {walls}")
    verdict = "[green]PASS[/green]" if report.passed else "[red]FAIL[/red]"
    console.print(f"verdict: {verdict}")


def main(scene_path=None, out_dir=None) -> int:
    if scene_path is None:
        args = sys.argv[1:]
        if len(args) != 2:
            print("usage: python -m orchestrator.validation.compare SCENE OUT_DIR", file=sys.stderr)
            return 2
        scene_path, out_dir = args
    from ..errors import SandstormError

    try:
        if out_dir is None:
            out_dir = Path("runs") / f"compare-{load_scene(resolve_scene_path(scene_path)).name}"
        report = compare(scene_path, out_dir)
    except SandstormError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print_report(report)
    return 0 if report.passed else 1


if __name__ == "__main__":
    sys.exit(main())
