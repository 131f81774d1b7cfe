"""Drag laws and void fraction against their closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.coupling.drag import LAWS, drag_coefficient, drag_force, terminal_velocity_m_s
from orchestrator.coupling.voidfraction import sphere_slab_fraction, void_fraction, volume_shares
from orchestrator.inputs.mesh import BlockMesh, graded_edges

D, RHO_F, MU = 3.3e-4, 1.2, 1.785e-5


@pytest.mark.parametrize("law", sorted(LAWS))
def test_stokes_limit(law):
    """At vanishing Re every law tends to Stokes drag 3 pi mu d (Di Felice: 0.63^2*... -> 4.8^2/24)."""
    k = drag_coefficient(law, np.array([[1e-9, 0, 0]]), np.zeros((1, 3)), np.array([1.0]), D, RHO_F, MU)[0]
    stokes = 3 * math.pi * MU * D
    factor = 4.8**2 / 24.0 if law == "di-felice" else 1.0
    assert k == pytest.approx(factor * stokes, rel=2e-3)


def test_di_felice_closed_form_at_re_10():
    w = 10 * MU / (RHO_F * D)
    alpha = 0.9
    re = 10 * alpha
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * math.exp(-((1.5 - math.log10(re)) ** 2) / 2)
    expected = 0.5 * cd * RHO_F * math.pi * D**2 / 4 * alpha**2 * w * w * alpha ** (-chi)
    f = drag_force("di-felice", np.array([[w, 0, 0]]), np.zeros((1, 3)), np.array([alpha]), D, RHO_F, MU)
    assert f[0, 0] == pytest.approx(expected, rel=1e-12)
    assert f[0, 1] == 0 and f[0, 2] == 0


def test_force_opposes_slip_in_any_direction():
    rng = np.random.default_rng(1)
    uf, up = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    for law in LAWS:
        f = drag_force(law, uf, up, np.full(50, 0.7), D, RHO_F, MU)
        assert np.all(np.einsum("ij,ij->i", f, uf - up) > 0)


def test_gidaspow_dilute_limit_is_schiller_naumann():
    uf = np.array([[2.0, 0, 0]])
    a = drag_coefficient("gidaspow", uf, np.zeros((1, 3)), np.array([0.999999]), D, RHO_F, MU)
    b = drag_coefficient("schiller-naumann", uf, np.zeros((1, 3)), np.array([1.0]), D, RHO_F, MU)
    assert a[0] == pytest.approx(b[0], rel=1e-4)


def test_terminal_velocity_balances_weight():
    vt = terminal_velocity_m_s("di-felice", D, 2650.0, RHO_F, MU)
    weight = (2650 - RHO_F) * math.pi * D**3 / 6 * 9.81
    k = drag_coefficient("di-felice", np.array([[vt, 0, 0]]), np.zeros((1, 3)), np.array([1.0]), D, RHO_F, MU)
    assert k[0] * vt == pytest.approx(weight, rel=1e-10)
    assert 1.0 < vt < 3.0  # 0.33 mm quartz in air settles at ~2 m/s


def test_sphere_slab_fraction_sums_to_one():
    edges = np.linspace(-1.0, 1.0, 9)
    w = sphere_slab_fraction(np.array([0.13]), 0.4, edges[:-1], edges[1:])
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    assert sphere_slab_fraction(np.array([0.0]), 1.0, np.array([0.0]), np.array([1.0]))[0] == pytest.approx(0.5)


def _mesh(nx=6, ny=8, lx=6e-3, ly=8e-3, depth=D, grading=1.0):
    return BlockMesh(nx, ny, 1, np.linspace(0, lx, nx + 1), graded_edges(ly, ny, grading), np.array([0.0, depth]))


@pytest.mark.parametrize("model", ["centre", "smoothed"])
def test_void_fraction_conserves_solid_volume(model):
    mesh = _mesh(grading=2.0)
    rng = np.random.default_rng(3)
    n = 300
    pos = np.column_stack([rng.uniform(0, 6e-3, n), rng.uniform(D / 2, 8e-3 - D / 2, n), np.zeros(n)])
    vf = void_fraction(mesh, pos, D / 2, model=model, alpha_min=0.01)
    assert vf.solid_volume.sum() == pytest.approx(n * math.pi * D**3 / 6, rel=1e-12)
    assert np.all((vf.alpha >= 0.01) & (vf.alpha <= 1.0))


def test_smoothed_spreads_across_the_periodic_boundary():
    mesh = _mesh()
    pos = np.array([[1e-5, 4e-3, 0.0]])  # straddles x = 0
    vf = void_fraction(mesh, pos, D / 2, model="smoothed")
    first, last = vf.solid_volume.reshape(8, 6)[:, 0].sum(), vf.solid_volume.reshape(8, 6)[:, -1].sum()
    assert first > 0 and last > 0 and first > last
    centre = void_fraction(mesh, pos, D / 2, model="centre")
    assert centre.solid_volume.reshape(8, 6)[:, -1].sum() == 0


def test_void_fraction_bound_is_reported():
    mesh = _mesh(nx=1, ny=1, lx=1e-3, ly=1e-3)
    pos = np.tile([[5e-4, 5e-4, 0.0]], (20, 1))
    vf = void_fraction(mesh, pos, D / 2, alpha_min=0.3)
    assert vf.bounded_cells == 1 and vf.alpha[0] == 0.3


def _exact_shares(mesh, pos, r):
    """Dense (N, cells) shares from the sphere-slab fractions cell by cell: x periodic (the sphere's
    images one length either side), the first and last rows in y taking what lies beyond them."""
    lx = mesh.x_edges[-1]
    ylo, yhi = mesh.y_edges[:-1].copy(), mesh.y_edges[1:].copy()
    ylo[0], yhi[-1] = -np.inf, np.inf
    out = np.zeros((len(pos), mesh.n_cells))
    for p, (x, y, _) in enumerate(pos):
        wx = sum(sphere_slab_fraction(np.array([x + s]), r, mesh.x_edges[:-1], mesh.x_edges[1:]) for s in (-lx, 0.0, lx))
        wy = sphere_slab_fraction(np.array([y]), r, ylo, yhi)
        out[p] = np.outer(wy, wx).ravel()
    return out


@pytest.mark.parametrize("rows_d", [2.0, 1.0, 0.5, 0.25])
def test_smoothed_shares_are_the_exact_slab_products(rows_d):
    """Rows at least a radius tall (d/2 and up) take the two-cap path, finer rows (d/4) the general
    one: both give the exact products of the sphere-slab fractions, on and across the periodic
    boundary and the walls."""
    ny = 12
    mesh = BlockMesh(5, ny, 1, np.linspace(0, 5 * D, 6), np.arange(ny + 1) * rows_d * D, np.array([0.0, D]))
    rng = np.random.default_rng(5)
    n = 400
    pos = np.column_stack([rng.uniform(-D, 6 * D, n), rng.uniform(-0.3 * D, (ny * rows_d + 0.3) * D, n), np.zeros(n)])
    pos[:4, 0] = [0.0, 1e-7, 5 * D - 1e-7, D]  # on the periodic boundary, and on a face
    got = volume_shares(mesh, pos, D / 2).toarray()
    assert np.allclose(got, _exact_shares(mesh, pos, D / 2), rtol=0, atol=1e-13)
    assert np.allclose(got.sum(axis=1), 1.0, rtol=0, atol=1e-13)
    vf = void_fraction(mesh, pos, D / 2, model="smoothed", alpha_min=0.0, with_shares=False)
    assert vf.shares is None
    assert np.allclose(vf.solid_volume, math.pi * D**3 / 6 * got.sum(axis=0), rtol=1e-12, atol=0)


def test_freed_memory_is_kept_on_glibc():
    from orchestrator.runtime.heap import keep_freed_memory

    assert keep_freed_memory()
