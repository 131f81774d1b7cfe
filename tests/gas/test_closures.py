"""The bed-aware closures of sandFoam, against closed forms (standalone runs, no particles).

- bedMixingLength, solid-fraction form: the written length is kappa times the integral of
  max(0, 1 - phi/phi_max) up each column, exactly; over a drag bed the stress is the
  imposed one and the log-law slope u*/kappa;
- bedMixingLength, air-velocity form: the written length is the solution of Duran's ODE
  integrated independently here from the written velocity;
- twoPhaseKEpsilon: in shear-free air over a uniform drag field, k and epsilon follow SedFoam's
  damping ODE stepped with the solver's own implicit-Euler split, to round-off, and nu_t is
  the smaller of Cmu k^2/epsilon and Cmu^(1/4) sqrt(k) l_b, l_b Duran's length.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from .gas_scenes import gas_scene
from orchestrator.gas import GasSolver, SolverControls, case_options
from orchestrator.gas.closure import KAPPA, PHI_MAX, R_C, KEpsilonCoeffs, TwoPhaseCoeffs
from orchestrator.gas.foamio import read_internal_field

pytestmark = pytest.mark.solver

PCG = SolverControls(n_outer=3, n_correctors=2, p_solver="PCG")


def run(tmp_path, profile, scene, *, dt, end, fields, writes=1, solver=PCG):
    opts = case_options(scene, "standalone", delta_t=dt, end_time=end, write_interval=end / writes,
                        log_interval=1000, solver=solver)
    g = GasSolver(scene, profile, options=opts, fields=fields)
    g.write_input(tmp_path)
    g.execute(tmp_path)
    res = g.read_results(tmp_path)
    return g, res, res.case_dir / res.case_dir.joinpath(f"{res.time:g}").name


def clear_height(alpha_rows, dy, y_edges):
    clear = np.maximum(0.0, 1.0 - (1.0 - alpha_rows) / PHI_MAX)
    below = np.concatenate([[0.0], np.cumsum(clear * dy)[:-1]])
    return below + 0.5 * clear * dy


def durans_length(mag_u_rows, edges, nu):
    """Duran's ODE for s = sqrt(l) solved row by row with scipy (|U| constant in a row); l at the centres."""
    out, sq = [], 0.0
    for j, u in enumerate(mag_u_rows):
        a = math.sqrt(u / (R_C * nu))

        def ds(_y, s_, a=a):
            x = a * s_[0]
            return [0.5 * KAPPA * a if x < 1e-9 else KAPPA * (1 - math.exp(-x)) / (2 * s_[0])]

        mid = solve_ivp(ds, (edges[j], 0.5 * (edges[j] + edges[j + 1])), [sq], rtol=1e-10, atol=1e-14).y[0, -1]
        out.append(mid**2)
        sq = solve_ivp(ds, (edges[j], edges[j + 1]), [sq], rtol=1e-10, atol=1e-14).y[0, -1]
    return np.array(out)


def test_mixing_length_solid_fraction_is_the_clear_height_integral(tmp_path, profile):
    """A bed of gas fraction 0.45 below 1 cm, a transition row, clear air above: l exact to 1e-9."""
    s = gas_scene(turbulence="mixing-length", u_star=0.3, cells_x=1, cells_y=30, height_y=0.05, grading_y=4.0)
    s = s.model_copy(update={"gas": s.gas.model_copy(update={"mixing_length": "solid-fraction"})})
    mesh = GasSolver(s, profile).mesh
    y = mesh.y_centres
    alpha_rows = np.where(y < 0.01, 0.45, 1.0)
    alpha_rows[np.argmax(y > 0.01)] = 0.8
    g, res, tdir = run(tmp_path, profile, s, dt=1e-4, end=1e-3, fields={"alpha": alpha_rows[mesh.row_index()]})
    length = mesh.by_rows(read_internal_field(tdir / "mixingLength", mesh.n_cells))
    expected = KAPPA * clear_height(alpha_rows, np.diff(mesh.y_edges), mesh.y_edges)
    print(f"MEASURED solid-fraction mixing length: max |l - l_exact| = {np.abs(length - expected).max():.2e} m")
    np.testing.assert_allclose(length, expected, rtol=1e-9, atol=1e-15)
    assert np.all(length[y < 0.01] == 0.0), "no length grows inside a bed packed beyond phi_max"


def test_mixing_length_over_a_drag_bed_is_a_constant_stress_log_layer(tmp_path, profile):
    """A bed (gas fraction 0.45, Ksl = 1e4 1/s) below 5 mm, u* = 0.5 m/s: stress = tau (2%) above the
    bed and the log-law slope u*/kappa (5%) between 1 and 8 cm."""
    u_star, rho, H, bed = 0.5, 1.2, 0.1, 0.005
    s = gas_scene(turbulence="mixing-length", u_star=u_star, cells_x=1, cells_y=40, height_y=H, density=rho)
    mesh = GasSolver(s, profile).mesh
    y = mesh.centres()[:, 1]
    in_bed = y < bed
    u0 = np.zeros((mesh.n_cells, 3))
    u0[:, 0] = np.where(in_bed, 0.0, u_star / KAPPA * np.log1p(np.maximum(y - bed, 0.0) / 1e-5))
    fields = {"U": u0, "alpha": np.where(in_bed, 0.45, 1.0), "Ksl": np.where(in_bed, 1e4, 0.0)}
    g, res, tdir = run(tmp_path, profile, s, dt=1e-3, end=15.0, fields=fields, writes=15)
    prev = g.read_results(tmp_path, res.times[-2])
    u, up = mesh.by_rows(res.U[:, 0]), mesh.by_rows(prev.U[:, 0])
    assert np.abs(u - up).max() / np.abs(u).max() < 1e-3, "not steady"
    yf, stress = res.shear_stress(rho)
    above = yf > bed + 0.002
    np.testing.assert_allclose(stress[above], rho * u_star**2, rtol=0.02)
    yc = mesh.y_centres
    sel = (yc > 0.01) & (yc < 0.08)
    slope = np.polyfit(np.log(yc[sel] - bed), u[sel], 1)[0]
    print(f"MEASURED mixing length over a drag bed: max |stress/tau - 1| above it"
          f" {np.abs(stress[above] / (rho * u_star**2) - 1).max():.2e}, slope/(u*/kappa) = {slope / (u_star / KAPPA):.4f}")
    assert slope == pytest.approx(u_star / KAPPA, rel=0.05)


def test_mixing_length_air_velocity_solves_durans_ode(tmp_path, profile):
    """The written length = the ODE dl/dy = kappa (1 - exp(-sqrt(|U| l/(Rc nu)))) from the written U (0.5 %)."""
    s = gas_scene(turbulence="mixing-length", u_star=0.3, cells_x=1, cells_y=30, height_y=0.05, grading_y=4.0)
    s = s.model_copy(update={"gas": s.gas.model_copy(update={"mixing_length": "air-velocity"})})
    mesh = GasSolver(s, profile).mesh
    y = mesh.centres()[:, 1]
    u0 = np.zeros((mesh.n_cells, 3))
    u0[:, 0] = 0.3 / KAPPA * np.log1p(y / 1e-5)
    g, res, tdir = run(tmp_path, profile, s, dt=1e-5, end=1e-5, fields={"U": u0})
    nu = s.gas.viscosity_pa_s / s.gas.density_kg_m3
    length = mesh.by_rows(read_internal_field(tdir / "mixingLength", mesh.n_cells))
    expected = durans_length(mesh.by_rows(np.linalg.norm(res.U, axis=1)), mesh.y_edges, nu)
    err = np.abs(length / expected - 1)
    print(f"MEASURED air-velocity mixing length: max relative error against the ODE {err.max():.2e};"
          f" l at the top {length[-1] * 1e3:.3g} mm (kappa y = {KAPPA * mesh.y_centres[-1] * 1e3:.3g} mm)")
    assert err.max() < 5e-3
    assert length[-1] < KAPPA * mesh.y_centres[-1], "the viscous damping shortens the length"


def two_phase_ode(k, eps, ksl, alpha, dt, steps, rho_s, rho_f):
    """sandFoam's split: epsilon first (old k), then k with the new epsilon, both implicit Euler."""
    c = KEpsilonCoeffs()
    tp = TwoPhaseCoeffs()

    def rate(k_, e_):
        st = rho_s * (1 - alpha) / (rho_f * ksl) * 6 * e_ / k_
        return 2 * ksl * (1 - math.exp(-tp.B * st)) / alpha

    for _ in range(steps):
        eps_new = eps / (1 + dt * (c.C2 * eps / k + tp.C3eps * rate(k, eps)))
        k = k / (1 + dt * (eps_new / k + rate(k, eps_new)))
        eps = eps_new
    return k, eps


def test_two_phase_damping_follows_sedfoams_ode(tmp_path, profile):
    """Shear-free air over a uniform drag field: k, epsilon = the damping ODE (1e-6) away from the wall;
    nu_t = min(Cmu k^2/epsilon, Cmu^(1/4) sqrt(k) l_b), l_b Duran's length of the written velocity (1e-4)."""
    s = gas_scene(turbulence="k-epsilon-two-phase", shear_stress=0.0, cells_x=1, cells_y=10, height_y=1.0)
    mesh = GasSolver(s, profile).mesh
    k0, eps0, ksl, alpha, dt, steps = 1.0, 10.0, 3.0e4, 0.5, 1e-6, 100
    fields = {"U": (1e-5, 0.0, 0.0), "k": k0, "epsilon": eps0, "Ksl": ksl, "alpha": alpha}
    g, res, tdir = run(tmp_path, profile, s, dt=dt, end=dt * steps, fields=fields)
    k_rows, eps_rows = mesh.by_rows(res.k), mesh.by_rows(res.epsilon)
    k_exp, eps_exp = two_phase_ode(k0, eps0, ksl, alpha, dt, steps, s.particles.density_kg_m3, s.gas.density_kg_m3)
    k_free, _ = two_phase_ode(k0, eps0, 1e-300, 1.0, dt, steps, 1.0, 1.0)
    inner = slice(2, 9)  # away from the wall function of the bottom row
    print(f"MEASURED two-phase damping over {steps * dt:g} s: k = {k_rows[inner].mean():.6g} (ODE {k_exp:.6g},"
          f" undamped {k_free:.6g}), epsilon = {eps_rows[inner].mean():.6g} (ODE {eps_exp:.6g})")
    np.testing.assert_allclose(k_rows[inner], k_exp, rtol=1e-6)
    np.testing.assert_allclose(eps_rows[inner], eps_exp, rtol=1e-6)
    assert k_exp < 0.1 * k_free, "the test must exercise the damping"
    nut = mesh.by_rows(read_internal_field(tdir / "nut", mesh.n_cells))
    c = KEpsilonCoeffs()
    nu = s.gas.viscosity_pa_s / s.gas.density_kg_m3
    lb = durans_length(mesh.by_rows(np.linalg.norm(res.U, axis=1)), mesh.y_edges, nu)
    expected = np.minimum(c.Cmu * k_rows**2 / eps_rows, c.Cmu**0.25 * np.sqrt(k_rows) * lb)
    print(f"MEASURED two-phase nu_t: {nut[inner].mean():.4g} m2/s (limited {expected[inner].mean():.4g},"
          f" unlimited {(c.Cmu * k_rows**2 / eps_rows)[inner].mean():.4g})")
    np.testing.assert_allclose(nut, expected, rtol=1e-4)
    assert np.all(expected[inner] < 0.5 * c.Cmu * k_rows[inner] ** 2 / eps_rows[inner]), "the limiter must act"
