"""Standalone validation of sandFoam (no coupler, no particles).

All cases are horizontally homogeneous channels: periodic x, wall at y = 0,
constant shear stress at the top. They are exactly 1D, so they use one cell in
x and the PCG pressure solver (an exactly-1D flow leaves p and Uy as round-off
noise, on which GAMG's coarsest level can divide by ~0). Steady state is
checked, not assumed: the profile must stop changing between the last two
written times.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from .gas_scenes import gas_scene
from orchestrator.gas import GasSolver, KEpsilonCoeffs, SolverControls, case_options

pytestmark = pytest.mark.solver

KAPPA = 0.41
# large time steps march these stiff 1D problems to steady state; the explicit
# parts of the PISO step then need outer correctors to stay stable
PSEUDO = SolverControls(n_outer=4, n_correctors=3, p_solver="PCG")


def run_standalone(tmp_path, profile, scene, *, dt, end, fields=None, solver=PSEUDO, k_epsilon=None, writes=5):
    opts = case_options(
        scene, "standalone", delta_t=dt, end_time=end, write_interval=end / writes, log_interval=50,
        solver=solver, k_epsilon=k_epsilon,
    )
    g = GasSolver(scene, profile, options=opts, fields=fields)
    g.write_input(tmp_path)
    g.execute(tmp_path)
    res = g.read_results(tmp_path)
    assert res.time == pytest.approx(end)
    prev = g.read_results(tmp_path, res.times[-2])
    return g, res, prev


def row_u(res):
    return res.mesh.by_rows(res.U[:, 0])


def assert_steady(res, prev, tol):
    u, u0 = row_u(res), row_u(prev)
    change = np.abs(u - u0).max() / np.abs(u).max()
    assert change < tol, f"not steady: profile changed by {change:.2e} between t = {prev.time} and {res.time}"


def test_laminar_couette_and_total_stress(tmp_path, profile):
    """Laminar, constant top shear: U = tau y / nu, stress = tau at every height (2%)."""
    rho, mu, tau = 1.2, 0.012, 0.012  # nu = 0.01 m2/s: diffusion time H^2/nu = 1 s
    s = gas_scene(cells_x=1, cells_y=50, height_y=0.1, density=rho, viscosity=mu, shear_stress=tau)
    g, res, prev = run_standalone(tmp_path, profile, s, dt=0.01, end=10.0)
    assert_steady(res, prev, 1e-4)
    y = res.mesh.y_centres
    np.testing.assert_allclose(row_u(res), (tau / rho) / (mu / rho) * y, rtol=2e-3)
    _, stress = res.shear_stress(rho)
    print(f"MEASURED laminar Couette: max |U/U_exact - 1| = {np.abs(row_u(res) / (tau / mu * y) - 1).max():.2e},"
          f" max |stress/tau - 1| = {np.abs(stress / tau - 1).max():.2e}")
    np.testing.assert_allclose(stress, tau, rtol=0.02)
    for log in ("log.blockMesh", "log.sandFoam"):
        assert (tmp_path / "gas" / log).is_file()


def fd_drag_layer(nu, tau, K, h, H, n=4001):
    """Independent 1D finite differences of d/dy(nu dU/dy) = K(y) U, U(0)=0, nu U'(H) = tau."""
    y = np.linspace(0.0, H, n)
    dy = y[1] - y[0]
    Ky = np.where(y < h, K, 0.0)
    Ky[np.isclose(y, h)] = 0.5 * K
    A = np.zeros((n, n))
    b = np.zeros(n)
    A[0, 0] = 1.0
    for i in range(1, n - 1):
        A[i, i - 1] = A[i, i + 1] = nu / dy**2
        A[i, i] = -2 * nu / dy**2 - Ky[i]
    # top: half control volume with the flux tau entering
    A[-1, -2] = nu / dy**2
    A[-1, -1] = -nu / dy**2 - 0.5 * Ky[-1]
    b[-1] = -tau / dy
    from scipy.linalg import solve_banded

    ab = np.zeros((3, n))
    ab[0, 1:] = np.diag(A, 1)
    ab[1, :] = np.diag(A)
    ab[2, :-1] = np.diag(A, -1)
    return y, solve_banded((1, 1), ab, b)


def test_laminar_static_drag_layer_matches_1d_solution(tmp_path, profile):
    """A uniform implicit drag Ksl in the lowest cells: steady profile vs 1D finite differences (1%)."""
    rho, mu, tau = 1.2, 0.012, 0.012
    nu, tau_k = mu / rho, tau / rho
    H, h, K = 0.1, 0.02, 100.0  # m = sqrt(K/nu) = 100 1/m, m h = 2
    s = gas_scene(cells_x=1, cells_y=100, height_y=H, density=rho, viscosity=mu, shear_stress=tau)
    from orchestrator.inputs.mesh import block_mesh

    yc = block_mesh(s).centres()[:, 1]
    ksl = np.where(yc < h, K, 0.0)
    g, res, prev = run_standalone(tmp_path, profile, s, dt=0.01, end=10.0, fields={"Ksl": ksl})
    assert_steady(res, prev, 1e-4)
    y_fd, u_fd = fd_drag_layer(nu, tau_k, K, h, H)
    # the FD solution itself against the closed form A sinh(m y) / linear above h
    m = math.sqrt(K / nu)
    a = tau_k / (nu * m * math.cosh(m * h))
    exact = np.where(y_fd < h, a * np.sinh(m * y_fd), a * math.sinh(m * h) + tau_k / nu * (y_fd - h))
    assert np.abs(u_fd - exact).max() < 1e-3 * exact.max()
    u = row_u(res)
    ref = np.interp(res.mesh.y_centres, y_fd, u_fd)
    err = np.abs(u - ref).max() / ref.max()
    print(f"MEASURED drag layer: max |U - U_1D| / U_top = {err:.2e}")
    assert err < 0.01, f"max deviation from the 1D solution {err:.2%} of U_top"
    # the drag layer carries the imposed stress down to the wall: stress above h is tau
    yf, stress = res.shear_stress(rho)
    above = yf > h + 0.005
    np.testing.assert_allclose(stress[above], tau, rtol=0.02)


def log_law_initial(scene, u_star, factor=0.8):
    from orchestrator.inputs.mesh import block_mesh

    bm = block_mesh(scene)
    y = bm.centres()[:, 1]
    nu = scene.gas.viscosity_pa_s / scene.gas.density_kg_m3
    y0 = nu / (9.0 * u_star)
    U = np.zeros((bm.n_cells, 3))
    U[:, 0] = factor * u_star / KAPPA * np.log(y / y0)  # 20% below the log law: the solver must get there
    return {"U": U, "k": np.full(bm.n_cells, u_star**2 / 0.3), "epsilon": u_star**3 / (KAPPA * y)}


def log_slope(res, H, lo=0.2, hi=0.9):
    """Least-squares dU/d(ln y) over lo*H < y < hi*H (away from the first cells and the top)."""
    y = res.mesh.y_centres
    u = row_u(res)
    sel = (y > lo * H) & (y < hi * H)
    return np.polyfit(np.log(y[sel]), u[sel], 1)[0], np.gradient(u, np.log(y))[sel]


@pytest.mark.parametrize(
    "coeffs",
    [KEpsilonCoeffs(), KEpsilonCoeffs.consistent_with_kappa(KAPPA)],
    ids=["standard", "sigmaEps-for-kappa-0.41"],
)
def test_k_epsilon_constant_stress_layer(tmp_path, profile, coeffs):
    """k-epsilon, u* = 0.5 m/s: total stress = imposed (2%) at every height; log-law slope u*/kappa (5%).

    The standard coefficients imply kappa = sqrt((C2-C1) sigmaEps sqrt(Cmu)) = 0.433, so
    their slope is compared with u*/0.433; sigmaEps = 1.167 makes the model's kappa 0.41,
    and that slope is compared with u*/0.41 (the log law U/u* = ln(y/y0)/0.41).
    """
    u_star, rho, H = 0.5, 1.2, 0.1
    tau = rho * u_star**2
    s = gas_scene(turbulence="k-epsilon", u_star=u_star, cells_x=1, cells_y=40, height_y=H, density=rho)
    g, res, prev = run_standalone(
        tmp_path, profile, s, dt=0.01, end=40.0, fields=log_law_initial(s, u_star), k_epsilon=coeffs,
        solver=SolverControls(n_outer=3, n_correctors=2, p_solver="PCG"),
    )
    assert_steady(res, prev, 2e-4)
    yf, stress = res.shear_stress(rho)
    np.testing.assert_allclose(stress, tau, rtol=0.02)
    slope, local = log_slope(res, H)
    expected = u_star / coeffs.kappa
    print(f"MEASURED k-epsilon kappa_model={coeffs.kappa:.4f}: max |stress/tau - 1| = {np.abs(stress / tau - 1).max():.2e},"
          f" fitted slope/(u*/kappa_model) = {slope / expected:.4f}, slope/(u*/0.41) = {slope / (u_star / KAPPA):.4f},"
          f" local range {local.min() / expected:.4f}..{local.max() / expected:.4f}")
    assert slope == pytest.approx(expected, rel=0.05), f"log-law slope {slope:.4f} vs u*/kappa = {expected:.4f}"
    assert np.all(np.abs(local / expected - 1) < 0.08)
    assert res.k is not None and res.epsilon is not None and np.all(res.k > 0)


def test_reduces_to_pimplefoam(tmp_path, profile):
    """alpha = 1, no drag: sandFoam and stock pimpleFoam give the same transient 2D field."""
    s = gas_scene(cells_x=16, cells_y=16, length_x=0.05, height_y=0.05, viscosity=1.2e-4, shear_stress=0.012)
    from orchestrator.inputs.mesh import block_mesh

    c = block_mesh(s).centres()
    U0 = np.zeros((len(c), 3))
    U0[:, 0] = 0.2 * np.sin(2 * np.pi * c[:, 0] / 0.05) * c[:, 1] / 0.05
    U0[:, 1] = 0.05 * np.cos(2 * np.pi * c[:, 0] / 0.05) * np.sin(np.pi * c[:, 1] / 0.05)
    solver = SolverControls(n_outer=1, n_correctors=2, p_solver="GAMG", p_tolerance=1e-10, u_tolerance=1e-12)
    results = {}
    for app in ("sandFoam", "pimpleFoam"):
        opts = case_options(s, "standalone", delta_t=2e-3, end_time=0.1, write_interval=0.1, solver=solver, application=app)
        g = GasSolver(s, profile, options=opts, fields={"U": U0})
        run = tmp_path / app
        g.write_input(run)
        g.run_tool(app, [])
        results[app] = g.read_results(run).U
    diff = np.abs(results["sandFoam"] - results["pimpleFoam"]).max()
    scale = np.abs(results["pimpleFoam"]).max()
    print(f"MEASURED sandFoam vs pimpleFoam: max |dU| = {diff:.2e} (max |U| = {scale:.3f})")
    assert scale > 0.01
    assert diff < 1e-6 * scale + 1e-9, f"sandFoam differs from pimpleFoam by {diff:.3e} (max |U| {scale:.3f})"
