"""The reference DEM's state and time loop (no files): what a coupler drives step by step.

Integration is LIGGGHTS' ``fix nve/sphere`` (velocity Verlet): half kick of v and w,
drift of x, neighbour check and rebuild, forces, half kick. Forces are, in LIGGGHTS'
order, pair contacts, walls, gravity, then the external force the caller set
(:attr:`ReferenceEngine.external_force`, e.g. the drag of a coupler). The first force
evaluation (LIGGGHTS' ``setup``) does not advance the tangential history.

Frozen bed: the initial state's type-2 grains (those whose centre starts at or below
``bed.frozen_below_m``, or the generated layer of ``bed.rough_layer_m``) are never
integrated (velocity and spin zero), as the deck integrates only the ``mobile`` group. They
still take part in contacts with m* = m/2, as in the deck (no ``fix freeze``).
"""

from __future__ import annotations

import pickle
from typing import Optional

import numpy as np

from ...errors import SolverFailed
from ...output.contacts import ContactFrame
from ...output.particles import ParticleFrame
from ...initial.placement import InitialState, initial_state
from ...scene.model import FROZEN_TYPE, MOBILE_TYPE
from ...scene import Scene
from ..base import NEIGHBOUR_SKIN_DIAMETERS
from .forces import contact_kernel, contact_law
from .neighbours import PairList, build_pairs
from .walls import scene_walls, wall_candidates

SOLVER_LABEL = "reference DEM"
SPHERE_INERTIA_FACTOR = 0.4
"""I = 0.4 m R^2 = m d^2 / 10 (a solid sphere), in 2D as in 3D."""


class ReferenceEngine:
    """Soft-sphere DEM state advanced with :meth:`step`.

    ``inertia_factor`` sets I = factor m R^2 (0.4: the sphere of the physics reference;
    0.5 would reproduce LIGGGHTS' ``dimension 2``, whose ``nve/sphere`` integrates disks; the
    project's 2D decks avoid it by a single sphere layer in a 3D box).
    """

    def __init__(self, scene: Scene, state: Optional[InitialState] = None, inertia_factor: float = SPHERE_INERTIA_FACTOR):
        self.scene = scene
        if scene.contact.rolling_friction is not None:
            raise SolverFailed(
                SOLVER_LABEL,
                f"contact.rolling_friction = {scene.contact.rolling_friction} is not implemented in the reference"
                " DEM (LIGGGHTS' rolling_friction cdt); remove it or run with --dem liggghts",
            )
        state = state if state is not None else initial_state(scene)
        p = scene.particles
        dom = scene.domain
        self.two_d = dom.dimension == "2d"
        self.dim = 2 if self.two_d else 3
        D = self.dim
        self.n = n = int(state.position_m.shape[0])
        self.radius = p.radius_m
        self.mass = p.mass_kg
        self.inertia_factor = float(inertia_factor)
        self.inertia = self.inertia_factor * self.mass * self.radius**2
        self.dt = scene.time.dem_dt_s
        self.skin = NEIGHBOUR_SKIN_DIAMETERS * p.diameter_m
        self.cutoff = 2.0 * self.radius + self.skin
        self._trigger2 = (0.5 * self.skin) ** 2
        if self.two_d:
            self.lengths = np.array([dom.length_x_m, dom.height_y_m])
            self.periodic = (dom.periodic_x, False)
        else:
            self.lengths = np.array([dom.length_x_m, dom.height_y_m, scene.depth_m])
            self.periodic = (dom.periodic_x, False, dom.z_boundary == "periodic")
        self.x = np.ascontiguousarray(state.position_m[:, :D].T, dtype=float)
        self.v = np.ascontiguousarray(state.velocity_m_s[:, :D].T, dtype=float)
        w = np.asarray(state.angular_velocity_rad_s, dtype=float)
        self.w = w[:, 2].copy() if self.two_d else np.ascontiguousarray(w.T)
        if state.atom_type is None and scene.bed is not None and scene.bed.frozen_below_m is not None:
            self.mobile = self.x[1] > scene.bed.frozen_below_m  # a state given without types
        else:
            self.mobile = ~state.frozen
        self.v[:, ~self.mobile] = 0.0
        if self.two_d:
            self.w[~self.mobile] = 0.0
        else:
            self.w[:, ~self.mobile] = 0.0
        h = 0.5 * self.dt
        self._kick_v = np.where(self.mobile, h / self.mass, 0.0)
        rot = p.rotation
        self._kick_w = np.where(self.mobile & rot, h / self.inertia, 0.0)
        self._base_force = np.zeros((D, n))
        if scene.gravity is not None:
            self._base_force[1] = -self.mass * scene.gravity.acceleration_m_s2
        self._ext = np.zeros((D, n))
        self._has_ext = False
        self.pair_law = contact_law(scene, wall=False)
        self.wall_law = contact_law(scene, wall=True)
        self.walls = scene_walls(scene)
        self.wall_shear = {wl.name: np.zeros((D, n)) for wl in self.walls}
        self.wall_cand: dict[str, np.ndarray] = {}
        self.pairs: Optional[PairList] = None
        self.shear = np.zeros((D, 0))
        self._shift_vec = np.zeros((D, 0))
        self.step_count = 0
        self.rebuilds = 0
        self.f = np.zeros((D, n))
        self.tq = np.zeros(n) if self.two_d else np.zeros((3, n))
        self._pair_force = np.zeros((D, 0))
        self._pair_touch = np.zeros(0, dtype=bool)
        self._rebuild()
        self._compute_forces(update_history=False)

    # ------------------------------------------------------------------ API
    DERIVED = ("scene", "pair_law", "wall_law", "walls")
    """Attributes rebuilt from the scene on load; everything else is state and is saved."""

    def save_state(self, path) -> None:
        """Write the whole state (a checkpoint): loading it continues bit for bit."""
        state = {k: v for k, v in vars(self).items() if k not in self.DERIVED}
        with open(path, "wb") as fh:
            pickle.dump(state, fh, protocol=pickle.HIGHEST_PROTOCOL)

    @classmethod
    def load_state(cls, scene: Scene, path) -> "ReferenceEngine":
        """An engine continuing from :meth:`save_state`'s file, for the same scene."""
        with open(path, "rb") as fh:
            state = pickle.load(fh)
        engine = cls.__new__(cls)
        engine.scene = scene
        engine.pair_law = contact_law(scene, wall=False)
        engine.wall_law = contact_law(scene, wall=True)
        engine.walls = scene_walls(scene)
        engine.__dict__.update(state)
        return engine

    @property
    def time_s(self) -> float:
        return self.step_count * self.dt

    @property
    def external_force(self) -> np.ndarray:
        """(N, 3) force added to every particle at each step until changed (N)."""
        out = np.zeros((self.n, 3))
        out[:, : self.dim] = self._ext.T
        return out

    @external_force.setter
    def external_force(self, value) -> None:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self.n, 3):
            raise ValueError(f"external_force must have shape ({self.n}, 3), got {arr.shape}")
        self._ext = np.ascontiguousarray(arr[:, : self.dim].T)
        self._has_ext = bool(np.any(self._ext))
        self._touching = True  # the next step must evaluate the new force before coasting

    def positions(self) -> np.ndarray:
        """(N, 3) centres, wrapped into the box along periodic directions."""
        out = np.zeros((self.n, 3))
        out[:, : self.dim] = self.x.T
        for k, per in enumerate(self.periodic):
            if per:
                out[:, k] = np.mod(out[:, k], self.lengths[k])
        return out

    def velocities(self) -> np.ndarray:
        out = np.zeros((self.n, 3))
        out[:, : self.dim] = self.v.T
        return out

    def angular_velocities(self) -> np.ndarray:
        out = np.zeros((self.n, 3))
        if self.two_d:
            out[:, 2] = self.w
        else:
            out[:] = self.w.T
        return out

    def forces(self) -> np.ndarray:
        out = np.zeros((self.n, 3))
        out[:, : self.dim] = self.f.T
        return out

    def kinetic_energy(self) -> tuple[float, float]:
        """(translational, rotational) kinetic energy in J."""
        ke = 0.5 * self.mass * float(np.einsum("ij,ij->", self.v, self.v))
        rke = 0.5 * self.inertia * float(np.sum(self.w * self.w))
        return ke, rke

    def step(self, n: int = 1) -> None:
        """Advance ``n`` steps with the current external force."""
        remaining = int(n)
        while remaining > 0:
            if self._can_coast():
                done = self._coast(remaining)
                remaining -= done
                if done:
                    continue
            self._step_once()
            remaining -= 1

    def _step_once(self) -> None:
        x, v, w = self.x, self.v, self.w
        v += self.f * self._kick_v
        w += self.tq * self._kick_w
        x += self.dt * v
        dd = x - self._x_build
        m2 = np.einsum("ij,ij->j", dd, dd).max() if self.n else 0.0
        if not (m2 <= self._trigger2):
            self.step_count += 1  # a failure during the rebuild names this step
            try:
                self._rebuild()
            finally:
                self.step_count -= 1
        self._compute_forces(update_history=True)
        v += self.f * self._kick_v
        w += self.tq * self._kick_w
        self.step_count += 1

    # Free flight of small systems: while no contact is active and none starts, the force is
    # constant and velocity Verlet reduces to running sums; np.cumsum adds in sequence, so
    # the coasted steps are bit-identical to stepping one by one.
    COAST_BUDGET = 400_000

    def _can_coast(self) -> bool:
        if self._touching:
            return False
        work = self.n * self.dim + (self.pairs.count if self.pairs is not None else 0)
        return work * 8 <= self.COAST_BUDGET

    def _coast(self, limit: int) -> int:
        D, n = self.dim, self.n
        work = n * D + self.pairs.count + sum(c.size for c in self.wall_cand.values()) + 1
        k = int(min(limit, max(1, self.COAST_BUDGET // (2 * work))))
        c = self.f * self._kick_v
        seq = np.empty((2 * k + 1, D, n))
        seq[0] = self.v
        seq[1:] = c
        vs = np.cumsum(seq, axis=0)
        xseq = np.empty((k + 1, D, n))
        xseq[0] = self.x
        np.multiply(self.dt, vs[1::2], out=xseq[1:])
        xs = np.cumsum(xseq, axis=0)
        dd = xs[1:] - self._x_build[None]
        m2 = np.einsum("kij,kij->kj", dd, dd).max(axis=1) if n else np.zeros(k)
        event = ~(m2 <= self._trigger2)
        pl = self.pairs
        R = self.radius
        if pl.count:
            d = xs[1:, :, pl.i] - xs[1:, :, pl.j] - self._shift_vec[None]
            event |= np.any(np.einsum("kij,kij->kj", d, d) < (2.0 * R) ** 2, axis=1)
        for wall in self.walls:
            cand = self.wall_cand[wall.name]
            if cand.size:
                dist = np.abs(xs[1:, wall.axis][:, cand] - wall.position_m)
                event |= np.any(dist <= R, axis=1)
        hits = np.flatnonzero(event)
        t = int(hits[0]) if hits.size else k  # steps 1..t are free; step t + 1 is not
        if t == 0:
            return 0
        self.x[...] = xs[t]
        self.v[...] = vs[2 * t]
        self.step_count += t
        return t

    def check(self) -> None:
        """Raise SolverFailed if a particle left the box or any value is not finite."""
        self._check_particles(self.step_count)

    def particle_frame(self) -> ParticleFrame:
        n = self.n
        return ParticleFrame(
            step=self.step_count,
            id=np.arange(1, n + 1, dtype=np.int64),
            position_m=self.positions(),
            velocity_m_s=self.velocities(),
            force_n=self.forces(),
            angular_velocity_rad_s=self.angular_velocities(),
            radius_m=np.full(n, self.radius),
            mass_kg=np.full(n, self.mass),
            type=np.where(self.mobile, MOBILE_TYPE, FROZEN_TYPE),
        )

    def contact_frame(self) -> ContactFrame:
        """Particle-particle contacts of the last force evaluation (like compute pair/gran/local)."""
        pl = self.pairs
        sel = np.flatnonzero(self._pair_touch)
        i, j = pl.i[sel], pl.j[sel]
        p1 = np.zeros((sel.size, 3))
        p2 = np.zeros((sel.size, 3))
        p1[:, : self.dim] = self.x[:, i].T
        p2[:, : self.dim] = (self.x[:, j] + self._shift_vec[:, sel]).T
        f1 = np.zeros((sel.size, 3))
        f1[:, : self.dim] = self._pair_force[:, sel].T
        return ContactFrame(
            step=self.step_count, position1_m=p1, position2_m=p2, id1=i + 1, id2=j + 1,
            periodic=np.any(pl.shift[:, sel] != 0, axis=0), force_on_1_n=f1,
        )

    @property
    def contact_count(self) -> int:
        return int(np.count_nonzero(self._pair_touch))

    # ------------------------------------------------------------ internals
    def _check_particles(self, step: int) -> None:
        bad_x = ~np.all(np.isfinite(self.x), axis=0)
        bad_v = ~np.all(np.isfinite(self.v), axis=0)
        bad_w = ~np.isfinite(self.w) if self.two_d else ~np.all(np.isfinite(self.w), axis=0)
        for bad, what in ((bad_x, "position"), (bad_v, "velocity"), (bad_w, "angular velocity")):
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise SolverFailed(
                    SOLVER_LABEL,
                    f"step {step}: particle {k + 1} has a non-finite {what}"
                    f" ({int(bad.sum())} particles affected); the contacts blew up (time step too large?)",
                )
        names = "xyz"
        for k in range(self.dim):
            if self.periodic[k]:
                continue
            c = self.x[k]
            hi = self.lengths[k]
            out = (c < 0.0) | (c > hi)
            if out.any():
                idx = int(np.flatnonzero(out)[0])
                raise SolverFailed(
                    SOLVER_LABEL,
                    f"step {step}: particle {idx + 1} was lost: {names[k]} = {c[idx]:.6g} m is outside"
                    f" the box [0, {hi:g}] (non-periodic boundary); {int(out.sum())} particles outside",
                )

    def _rebuild(self) -> None:
        for k, per in enumerate(self.periodic):
            if per:
                np.mod(self.x[k], self.lengths[k], out=self.x[k])
        self._check_particles(self.step_count)
        new = build_pairs(self.x, self.lengths, self.periodic, self.cutoff)
        shift_vec = new.shift.astype(float) * self.lengths[:, None]
        shear = np.zeros((self.dim, new.count))
        old = self.pairs
        if old is not None and old.count and new.count and self.pair_law.tangential:
            pos = np.searchsorted(old.key, new.key)
            pos = np.minimum(pos, old.count - 1)
            match = old.key[pos] == new.key
            if match.any():
                # LIGGGHTS keeps the history only of pairs touching at the rebuild
                d = self.x[:, new.i] - self.x[:, new.j] - shift_vec
                touching = np.einsum("ij,ij->j", d, d) < (2.0 * self.radius) ** 2
                match &= touching
                shear[:, match] = self.shear[:, pos[match]]
        self.pairs = new
        self.shear = shear
        self._shift_vec = shift_vec
        self._x_build = self.x.copy()
        reach = self.radius + self.skin
        self.wall_cand = {wl.name: wall_candidates(self.x, wl, reach) for wl in self.walls}
        self.rebuilds += 1

    def _compute_forces(self, update_history: bool) -> None:
        f = self._base_force.copy()
        tq = np.zeros_like(self.tq)
        touching = False
        n = self.n
        R = self.radius
        pl = self.pairs
        if pl.count:
            i, j = pl.i, pl.j
            delta = self.x[:, i] - self.x[:, j] - self._shift_vec
            r = np.sqrt(np.einsum("ij,ij->j", delta, delta))
            dn = 2.0 * R - r
            touch = dn > 0.0
            en = delta / r
            vr = self.v[:, i] - self.v[:, j]
            cr = R - 0.5 * dn
            if self.two_d:
                wl = cr * (self.w[i] + self.w[j])
            else:
                wl = cr * (self.w[:, i] + self.w[:, j])
            force, torque, shear = contact_kernel(
                self.pair_law, en, dn, touch, vr, wl, cr, self.shear, self.dt, update_history
            )
            if shear is not None:
                self.shear = shear
            for k in range(self.dim):
                f[k] += np.bincount(i, force[k], n) - np.bincount(j, force[k], n)
            if self.pair_law.tangential:
                if self.two_d:
                    tq += np.bincount(i, torque, n) + np.bincount(j, torque, n)
                else:
                    for k in range(3):
                        tq[k] += np.bincount(i, torque[k], n) + np.bincount(j, torque[k], n)
            self._pair_force = force
            self._pair_touch = touch
            touching = bool(touch.any())
        else:
            self._pair_force = np.zeros((self.dim, 0))
            self._pair_touch = np.zeros(0, dtype=bool)
        for wall in self.walls:
            c = self.wall_cand[wall.name]
            if c.size == 0:
                continue
            side = self.x[wall.axis, c] - wall.position_m
            dist = np.abs(side)
            dn = R - dist
            touch = dn >= 0.0
            hist = self.wall_shear[wall.name]
            if not touch.any():
                hist[:, c] = 0.0
                continue
            touching = True
            en = np.zeros((self.dim, c.size))
            en[wall.axis] = np.where(side >= 0.0, 1.0, -1.0)
            vr = self.v[:, c]
            cr = R - 0.5 * dn
            wl = cr * (self.w[c] if self.two_d else self.w[:, c])
            force, torque, shear = contact_kernel(
                self.wall_law, en, dn, touch, vr, wl, cr, hist[:, c], self.dt, update_history
            )
            f[:, c] += force
            if self.wall_law.tangential:
                if self.two_d:
                    tq[c] += torque
                else:
                    tq[:, c] += torque
                hist[:, c] = np.where(touch, shear, 0.0)
        if self._has_ext:
            f += self._ext
        self.f = f
        self.tq = tq
        self._touching = touching
