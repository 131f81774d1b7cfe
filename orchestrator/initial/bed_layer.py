"""The rough fixed bed: a generated layer of frozen grains under the mobile bed.

The seed paper treats "the bottom of the sand bed as a fixed surface; all particles below
that surface are at rest". ``[bed] rough_layer_m = t`` builds that surface: a random, dense,
non-overlapping packing of grains of the scene's diameter between y = 0 and y = t, over the
whole periodic x length (and the periodic z depth in 3D). The grains are extra particles
(not part of ``particles.count``), atom type 2, and frozen for the whole run (never
integrated, velocity zero). The layer's top is rough at the grain scale, so the mobile
grains resting on it lodge in its hollows instead of sliding over a flat wall.

Method: sequential ballistic deposition with rolling, the steepest-descent packing of
Visscher & Bolsterli (Nature 239, 504, 1972). Each grain drops at a random x (and z),
falls vertically until it touches a grain or the floor, then rolls down over the grains it
touches, quasi-statically, until it is stable: on the floor, or held by two grains (2D:
disks of diameter d in the x-y plane) or three grains (3D) whose contact forces balancing
its weight are all compressive. While it rolls on one grain it follows the great circle of
steepest descent; on two grains (3D) the circle around their common axis; it leaves a grain
when that contact's force would turn tensile. Every event (touching another grain or the
floor, leaving a grain) is found in closed form, so contacts are exact to round-off.
A grain whose resting centre lies above t - r (it would stick out of the layer) is
discarded. Deposition stops after ``STOP_DISCARDS_PER_COLUMN`` x (number of grain columns:
L_x/d in 2D, L_x D_z/d^2 in 3D) consecutive discards: no hole the grains can reach is left
below the cap. The random numbers come from ``particles.seed`` (a stream of their own,
independent of the mobile grains' placement), so the layer is the same for every solver
and every run of a scene.

Measured (``tests/initial/test_rough_bed.py`` prints them): 2D disks pack at an area fraction of
about 0.82 in the bulk of the layer (random packing of disks: 0.80-0.84); 3D spheres at a
volume fraction of about 0.58 (Visscher & Bolsterli: 0.582).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional

import numpy as np

from . import layer_cache

STOP_DISCARDS_PER_COLUMN = 20
"""Consecutive discarded grains, per grain column of the layer, that end the deposition."""
MAX_STAGES = 400
"""Rolling stages one grain may take before it is given up (a degenerate configuration)."""
CONTACT_TOL = 1e-10
"""A resting grain must keep every centre distance >= d (1 - CONTACT_TOL), else it is discarded."""
_EPS = 1e-12
_HALF_PI = 0.5 * math.pi
_KEY_HALF = 8
_KEY_BASE = 2 * _KEY_HALF + 1
"""Keys of periodic images: grain index x 17^2 + (image in x + 8) x 17 + (image in z + 8)."""
SEED_STREAM = 0x0B0D
"""Second word of the layer's seed sequence: its random numbers never coincide with the placement's."""


@dataclass(frozen=True)
class RoughLayer:
    """A generated frozen layer: centres and how well it packs."""

    position_m: np.ndarray  # (M, 3); z = 0 in 2D
    length_x_m: float
    depth_z_m: Optional[float]  # None: 2D
    thickness_m: float
    diameter_m: float
    attempts: int
    discarded: int
    given_up: int  # grains dropped in a degenerate configuration (counted in discarded)

    @property
    def count(self) -> int:
        return int(self.position_m.shape[0])

    @property
    def two_d(self) -> bool:
        return self.depth_z_m is None

    def band_fraction(self, y0: float, y1: float) -> float:
        """Solid fraction between heights y0 and y1: area fraction of the disks in 2D, volume
        fraction of the spheres in 3D (exact: each grain's part inside the band)."""
        r = 0.5 * self.diameter_m
        y = self.position_m[:, 1]
        u0 = np.clip((y0 - y) / r, -1.0, 1.0)
        u1 = np.clip((y1 - y) / r, -1.0, 1.0)
        if self.two_d:
            below = lambda u: r * r * (np.arccos(-u) + u * np.sqrt(1.0 - u * u))  # noqa: E731
            return float(np.sum(below(u1) - below(u0)) / (self.length_x_m * (y1 - y0)))
        below = lambda u: math.pi * r**3 * (1.0 + u) ** 2 * (2.0 - u) / 3.0  # noqa: E731
        return float(np.sum(below(u1) - below(u0)) / (self.length_x_m * self.depth_z_m * (y1 - y0)))

    @property
    def fraction(self) -> float:
        """Solid fraction of the whole layer, 0 <= y <= thickness (area in 2D, volume in 3D)."""
        return self.band_fraction(0.0, self.thickness_m)

    @property
    def bulk_fraction(self) -> Optional[float]:
        """Solid fraction one diameter away from the floor and from the layer's top (None when
        the layer is thinner than 3 d: it has no bulk)."""
        d = self.diameter_m
        if self.thickness_m < 3.0 * d:
            return None
        return self.band_fraction(d, self.thickness_m - d)

    @property
    def slab_volume_fraction(self) -> float:
        """Volume fraction of the spheres in the layer's slab (2D: the slab one diameter deep)."""
        if self.two_d:
            return self.fraction * 2.0 / 3.0  # sphere volume / (disk area x d)
        return self.fraction

    def as_dict(self) -> dict:
        """The layer's numbers for run.json."""
        return {
            "rough_layer_particles": self.count,
            "rough_layer_thickness_m": self.thickness_m,
            "rough_layer_top_m": float(self.position_m[:, 1].max() + 0.5 * self.diameter_m) if self.count else 0.0,
            "rough_layer_slab_volume_fraction": self.slab_volume_fraction,
            "rough_layer_bulk_fraction": self.bulk_fraction,
            "rough_layer_fraction_kind": "area (disks)" if self.two_d else "volume",
            "rough_layer_fraction": self.fraction,
            "rough_layer_attempts": self.attempts,
            "rough_layer_discarded": self.discarded,
        }


def scene_layer(scene) -> Optional[RoughLayer]:
    """The scene's generated layer, or None when it asks for none (cached: every caller of a
    scene gets the same grains)."""
    bed = scene.bed
    if bed is None or bed.rough_layer_m is None:
        return None
    dom = scene.domain
    depth = None if dom.dimension == "2d" else float(scene.depth_m)
    return generate_layer(float(dom.length_x_m), depth, float(bed.rough_layer_m),
                          float(scene.particles.diameter_m), int(scene.particles.seed))


@lru_cache(maxsize=16)
def generate_layer(length_x_m: float, depth_z_m: Optional[float], thickness_m: float, diameter_m: float,
                   seed: int) -> RoughLayer:
    """The layer of :func:`deposit_layer`, kept in memory and, when it was slow to make, on disk
    (``orchestrator.initial.layer_cache``)."""
    params = (length_x_m, depth_z_m, thickness_m, diameter_m, seed)
    return _from_arrays(params, layer_cache.cached(params, Path(__file__), lambda: _to_arrays(deposit_layer(*params))))


def deposit_layer(length_x_m: float, depth_z_m: Optional[float], thickness_m: float, diameter_m: float,
                  seed: int) -> RoughLayer:
    """Deposit the layer: periodic x (and z when ``depth_z_m`` is given; None is 2D), floor at
    y = 0, every grain wholly below ``thickness_m``."""
    dep = _Deposition(length_x_m, depth_z_m, thickness_m, diameter_m, seed)
    dep.run()
    pos = dep.positions()
    pos.setflags(write=False)
    return RoughLayer(pos, length_x_m, depth_z_m, thickness_m, diameter_m, dep.attempts, dep.discarded,
                      dep.given_up)


def _to_arrays(layer: RoughLayer) -> dict:
    return {"position_m": layer.position_m, "counts": np.array([layer.attempts, layer.discarded, layer.given_up])}


def _from_arrays(params: tuple, arrays: dict) -> RoughLayer:
    pos = np.array(arrays["position_m"], dtype=float)
    pos.setflags(write=False)
    attempts, discarded, given_up = (int(v) for v in arrays["counts"])
    return RoughLayer(pos, *params[:4], attempts, discarded, given_up)


MOBILE_SEED_STREAM = 0x0B0E
"""Second word of the deposited mobile grains' seed sequence (``particles.placement = "deposited"``)."""
MAX_ATTEMPTS_PER_GRAIN = 50


def deposit_grains(base_m: Optional[np.ndarray], count: int, length_x_m: float, depth_z_m: Optional[float],
                   diameter_m: float, seed: int) -> np.ndarray:
    """``count`` grains deposited one by one, by the same fall and roll as the layer, onto the
    grains ``base_m`` (M, 3; None or empty: onto the floor), with no cap: a random packing at
    rest, every grain held by its contacts. Returns their centres (count, 3)."""
    dep = _Deposition(length_x_m, depth_z_m, math.inf, diameter_m, seed, stream=MOBILE_SEED_STREAM)
    for q in (() if base_m is None else np.asarray(base_m, float)):
        dep._add(q)
    first = dep.n
    limit = MAX_ATTEMPTS_PER_GRAIN * count + 1000
    while dep.n - first < count and dep.attempts < limit:
        dep.attempts += 1
        x = dep.rng.uniform(0.0, length_x_m)
        z = 0.0 if dep.two_d else dep.rng.uniform(0.0, depth_z_m)
        try:
            p = dep._settle(np.array([x, math.inf, z]))
        except _GiveUp:
            continue
        if p is not None and dep._clear(p):
            dep._add(p)
    if dep.n - first < count:
        raise RuntimeError(f"deposited {dep.n - first} of {count} grains in {dep.attempts} drops")
    return dep.positions()[first:]


class _GiveUp(Exception):
    """A grain met a configuration the quasi-static rules do not resolve; it is discarded."""


class _Deposition:
    def __init__(self, lx: float, dz: Optional[float], thickness: float, d: float, seed: int,
                 stream: int = SEED_STREAM):
        self.lx = lx
        self.dz = dz
        self.two_d = dz is None
        self.d = d
        self.r = 0.5 * d
        self.y_cap = thickness - self.r
        self.rng = np.random.default_rng([int(seed), stream])
        self.pos = np.zeros((1024, 3))
        self.n = 0
        # grid of the (x, z) plane: cells at least 2 d wide, so the 3 x 3 around a point
        # hold every grain within 2 d of it horizontally
        self.nx = max(1, int(lx // (2.0 * d)))
        self.nz = 1 if self.two_d else max(1, int(dz // (2.0 * d)))
        self.cells: dict[tuple[int, int], list[int]] = {}
        sx = (-lx, 0.0, lx)
        sz = (0.0,) if self.two_d else (-dz, 0.0, dz)
        self.shifts = np.array([(a, 0.0, b) for a in sx for b in sz])
        self.attempts = 0
        self.discarded = 0
        self.given_up = 0

    # ------------------------------------------------------------ bookkeeping
    def positions(self) -> np.ndarray:
        return self.pos[: self.n].copy()

    def _cell(self, x: float, z: float) -> tuple[int, int]:
        ix = int(x / self.lx * self.nx) % self.nx
        iz = 0 if self.two_d else int(z / self.dz * self.nz) % self.nz
        return ix, iz

    def _add(self, p: np.ndarray) -> None:
        if self.n == self.pos.shape[0]:
            self.pos = np.concatenate([self.pos, np.zeros_like(self.pos)])
        q = p.copy()
        q[0] %= self.lx
        if not self.two_d:
            q[2] %= self.dz
        self.pos[self.n] = q
        self.cells.setdefault(self._cell(q[0], q[2]), []).append(self.n)
        self.n += 1

    def _near(self, x: float, z: float, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """Centres (periodic images included) within ``reach`` of (x, z) horizontally, and
        their keys (grain and image)."""
        # look up the point's image in the box, then shift the answers back to the point
        ox = x - x % self.lx
        oz = 0.0 if self.two_d else z - z % self.dz
        x, z = x - ox, z - oz
        ix, iz = self._cell(x, z)
        xs = range(self.nx) if self.nx < 3 else ((ix - 1) % self.nx, ix, (ix + 1) % self.nx)
        if self.two_d:
            zs = (0,)
        else:
            zs = range(self.nz) if self.nz < 3 else ((iz - 1) % self.nz, iz, (iz + 1) % self.nz)
        idx = []
        for a in set(xs):
            for b in set(zs):
                idx.extend(self.cells.get((a, b), ()))
        if not idx:
            return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
        idx = np.asarray(idx, dtype=np.int64)
        img = self.pos[idx][:, None, :] + self.shifts[None, :, :]  # (k, images, 3)
        img = img.reshape(-1, 3)
        idx = np.repeat(idx, self.shifts.shape[0])
        h2 = (img[:, 0] - x) ** 2 + (img[:, 2] - z) ** 2
        keep = h2 <= reach * reach
        img = img[keep]
        idx = idx[keep]
        if ox or oz:
            img = img + np.array([ox, 0.0, oz])
        # the key names the image in the grain's own frame, whatever frame the query came from
        kx = np.rint((img[:, 0] - self.pos[idx, 0]) / self.lx).astype(np.int64)
        kz = np.zeros_like(kx) if self.two_d else np.rint((img[:, 2] - self.pos[idx, 2]) / self.dz).astype(np.int64)
        return img, idx * _KEY_BASE**2 + (kx + _KEY_HALF) * _KEY_BASE + (kz + _KEY_HALF)

    # ------------------------------------------------------------ deposition
    def run(self) -> None:
        if self.two_d:
            columns = self.lx / self.d
        else:
            columns = self.lx * self.dz / (self.d * self.d)
        stop = max(50, int(math.ceil(STOP_DISCARDS_PER_COLUMN * columns)))
        # the most grains the layer could hold (hexagonal limit), a bound on the attempts
        if self.two_d:
            most = self.lx * (self.y_cap + self.r) / (math.pi * self.r**2) * 0.9069
        else:
            most = self.lx * self.dz * (self.y_cap + self.r) / (4.0 / 3.0 * math.pi * self.r**3) * 0.7405
        max_attempts = int(50 * (most + 1)) + 100 * stop
        run = 0
        while run < stop and self.attempts < max_attempts:
            self.attempts += 1
            x = self.rng.uniform(0.0, self.lx)
            z = 0.0 if self.two_d else self.rng.uniform(0.0, self.dz)
            try:
                p = self._settle(np.array([x, math.inf, z]))
            except _GiveUp:
                self.given_up += 1
                p = None
            if p is None or p[1] > self.y_cap + _EPS * self.d or not self._clear(p):
                self.discarded += 1
                run += 1
                continue
            self._add(p)
            run = 0

    def _clear(self, p: np.ndarray) -> bool:
        c, _ = self._near(p[0], p[2], self.d)
        if c.shape[0] == 0:
            return True
        dist = np.sqrt(np.sum((c - p) ** 2, axis=1))
        return bool(dist.min() >= self.d * (1.0 - CONTACT_TOL))

    def _settle(self, p: np.ndarray) -> Optional[np.ndarray]:
        """Where a grain dropped at p comes to rest (raises _GiveUp in a degenerate configuration)."""
        state = ("fall", (), ())
        for _ in range(MAX_STAGES):
            kind, supports, exclude = state
            if kind == "fall":
                p, state = self._fall(p, exclude)
            elif kind == "roll1":
                p, state = self._roll1(p, supports[0], exclude)
            elif kind == "roll2":
                p, state = self._roll2(p, supports[0], supports[1], exclude)
            else:
                return p
        raise _GiveUp()

    # A support is (key, centre); ``exclude`` holds the keys a stage must not collide with
    # (the grains the grain just left: it touches them and moves away).
    def _fall(self, p, exclude):
        d = self.d
        c, keys = self._near(p[0], p[2], d)
        best_h, best = self.r, None
        if c.shape[0]:
            h2 = (c[:, 0] - p[0]) ** 2 + (c[:, 2] - p[2]) ** 2
            ok = h2 < d * d
            if exclude:
                ok &= ~np.isin(keys, exclude)
            if ok.any():
                top = c[ok, 1] + np.sqrt(d * d - h2[ok])
                below = top <= p[1] + _EPS * d
                if below.any():
                    k = int(np.argmax(np.where(below, top, -np.inf)))
                    if top[k] > best_h:
                        best_h = float(top[k])
                        best = (int(keys[ok][k]), c[ok][k].copy())
        q = np.array([p[0], best_h, p[2]])
        if best is None:
            return q, ("rest", (), ())
        return q, ("roll1", (best,), ())

    def _roll1(self, p, sup, exclude):
        """Roll over one grain along the great circle of steepest descent."""
        d = self.d
        key, c = sup
        rel = p - c
        h = np.array([rel[0], 0.0, rel[2]])
        hn = math.hypot(rel[0], rel[2])
        if hn < _EPS * d:
            if self.two_d:
                h = np.array([1.0 if self.rng.random() < 0.5 else -1.0, 0.0, 0.0])
            else:
                a = self.rng.uniform(0.0, 2.0 * math.pi)
                h = np.array([math.cos(a), 0.0, math.sin(a)])
        else:
            h = h / hn
        theta0 = math.atan2(hn, rel[1])
        if theta0 >= _HALF_PI - _EPS:
            return p, ("fall", (), (key,))
        cand, keys = self._near(c[0], c[2], 2.0 * d)
        t_best, k_best = math.inf, None
        if cand.shape[0]:
            ok = keys != key
            if exclude:
                ok &= ~np.isin(keys, exclude)
            D = cand[ok] - c
            kk = keys[ok]
            R2 = np.einsum("ij,ij->i", D, D)
            a = D @ h
            b = D[:, 1]
            rho = np.hypot(a, b)
            with np.errstate(divide="ignore", invalid="ignore"):
                q = R2 / (2.0 * d * rho)
            reach = (R2 <= 4.0 * d * d) & (rho > 0) & (q <= 1.0)
            if reach.any():
                phi = np.arctan2(a[reach], b[reach])
                alpha = np.arccos(q[reach])
                enter = phi - alpha
                leave = phi + alpha
                hit = (enter >= theta0 - 1e-9) & (enter <= _HALF_PI) & (leave > theta0)
                if hit.any():
                    j = int(np.argmin(np.where(hit, enter, np.inf)))
                    t_best = max(float(enter[j]), theta0)
                    sel = np.flatnonzero(reach)[j]
                    k_best = (int(kk[sel]), cand[ok][sel].copy())
        floor = c[1] - self.r <= 1e-9 * d
        if k_best is not None and (t_best < _HALF_PI or not floor):
            q = c + d * (math.sin(t_best) * h + math.cos(t_best) * np.array([0.0, 1.0, 0.0]))
            return q, self._two(q, sup, k_best)
        q = c + d * h  # level with the grain's centre
        if floor:
            q[1] = max(q[1], self.r)
            return q, ("rest", (), ())
        return q, ("fall", (), (key,))

    def _normal(self, p, sup):
        return (p - sup[1]) / self.d

    def _two(self, p, s1, s2):
        """Touching two grains: held by both (2D: rest), or roll on the one that holds it."""
        if not self.two_d:
            return ("roll2", (s1, s2), ())
        n1, n2 = self._normal(p, s1), self._normal(p, s2)
        det = n1[0] * n2[1] - n2[0] * n1[1]
        if abs(det) < 1e-12:
            return ("fall", (), (s1[0], s2[0]))
        # (0, 1) = l1 n1 + l2 n2
        l1 = -n2[0] / det
        l2 = n1[0] / det
        if l1 >= 0 and l2 >= 0:
            return ("rest", (), ())
        if l1 < 0 and l2 < 0:
            return ("fall", (), (s1[0], s2[0]))
        if l1 < 0:
            return ("roll1", (s2,), (s1[0],))
        return ("roll1", (s1,), (s2[0],))

    def _roll2(self, p, s1, s2, exclude):
        """3D: roll in the groove of two grains, on the circle around their common axis."""
        d = self.d
        c1, c2 = s1[1], s2[1]
        cv = c2 - c1
        L = float(np.linalg.norm(cv))
        ax = cv / L
        m = 0.5 * (c1 + c2)
        rho2 = d * d - 0.25 * L * L
        if rho2 <= (1e-6 * d) ** 2:
            raise _GiveUp()
        rho = math.sqrt(rho2)
        e1 = p - m
        e1 = e1 - (e1 @ ax) * ax
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(ax, e1)
        if e2[1] > 0:
            e2 = -e2
        elif abs(e2[1]) < _EPS and e1[1] > 0 and self.rng.random() < 0.5:
            e2 = -e2
        ya = ax[1]
        # contact forces holding the weight: l1 = d (ya/L + ey/(2 rho)), l2 = d (-ya/L + ey/(2 rho))
        T = 2.0 * rho * abs(ya) / L
        if e1[1] < T - 1e-12:
            return p, self._leave_groove(p, s1, s2, ya)
        A = math.hypot(e1[1], e2[1])
        psi = math.atan2(e2[1], e1[1])
        phi_end = psi + math.acos(min(1.0, T / A)) if A > 0 else 0.0
        phi_end = max(phi_end, 0.0)
        event, phi_ev, third = "leave", phi_end, None
        # the floor
        if A > 0:
            cf = (self.r - m[1]) / (rho * A)
            if -1.0 <= cf <= 1.0:
                phi_f = psi + math.acos(cf)
                if -1e-12 <= phi_f <= phi_ev:
                    event, phi_ev = "floor", max(phi_f, 0.0)
        # a third grain
        cand, keys = self._near(m[0], m[2], 2.0 * d)
        if cand.shape[0]:
            ok = (keys != s1[0]) & (keys != s2[0])
            if exclude:
                ok &= ~np.isin(keys, exclude)
            B = cand[ok] - m
            kk = keys[ok]
            B2 = np.einsum("ij,ij->i", B, B)
            Q = (B2 + rho2 - d * d) / (2.0 * rho)
            bc = B @ e1
            bs = B @ e2
            Rk = np.hypot(bc, bs)
            with np.errstate(divide="ignore", invalid="ignore"):
                qk = Q / Rk
            reach = (Rk > 0) & (qk <= 1.0) & (qk >= -1.0)
            if reach.any():
                phik = np.arctan2(bs[reach], bc[reach])
                alpha = np.arccos(qk[reach])
                enter = np.mod(phik - alpha, 2.0 * math.pi)
                inside = enter + 2.0 * alpha > 2.0 * math.pi  # overlapping at phi = 0 (touching, leaving)
                enter = np.where(enter > 2.0 * math.pi - 1e-9, 0.0, enter)
                hit = ~inside & (enter <= phi_ev)
                if hit.any():
                    j = int(np.argmin(np.where(hit, enter, np.inf)))
                    sel = np.flatnonzero(reach)[j]
                    event, phi_ev = "third", float(enter[j])
                    third = (int(kk[sel]), cand[ok][sel].copy())
        q = m + rho * (math.cos(phi_ev) * e1 + math.sin(phi_ev) * e2)
        if event == "floor":
            q[1] = max(q[1], self.r)
            return q, ("rest", (), ())
        if event == "leave":
            return q, self._leave_groove(q, s1, s2, ya)
        return q, self._three(q, s1, s2, third)

    def _leave_groove(self, p, s1, s2, ya):
        if abs(ya) < 1e-12:
            return ("fall", (), (s1[0], s2[0]))
        if ya > 0:  # s2 is the higher grain: its contact lets go first
            return ("roll1", (s1,), (s2[0],))
        return ("roll1", (s2,), (s1[0],))

    def _three(self, p, s1, s2, s3):
        """3D: touching three grains: held by all three (rest), or roll on those that hold it."""
        sups = (s1, s2, s3)
        N = np.column_stack([self._normal(p, s) for s in sups])
        try:
            lam = np.linalg.solve(N, np.array([0.0, 1.0, 0.0]))
        except np.linalg.LinAlgError:
            raise _GiveUp() from None
        if not np.all(np.isfinite(lam)):
            raise _GiveUp()
        neg = lam < 0
        if not neg.any():
            return ("rest", (), ())
        keep = [s for s, bad in zip(sups, neg) if not bad]
        drop = tuple(s[0] for s, bad in zip(sups, neg) if bad)
        if len(keep) == 2:
            return ("roll2", tuple(keep), drop)
        if len(keep) == 1:
            return ("roll1", tuple(keep), drop)
        return ("fall", (), drop)
