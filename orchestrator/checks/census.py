"""What the watchdog needs to know about the particles of one state, without the particles.

A :class:`ParticleCensus` is computed where the particles are (the coupler for a DEM in its
own process, each LIGGGHTS rank for its own particles) and combined across ranks; the
watchdog checks it (``Watchdog.check_census``). It holds, for one state and its drag forces:
the particle count; the first (lowest-id) particle with a non-finite position, velocity or
force and how many there are; the first one outside a bounded axis of the box; the fastest
particle and how many exceed the speed bound; the sum of the streamwise velocities (the
transport rate) and of |F| (the scale of the momentum balance).

It travels as a fixed row of floats (:data:`WIDTH`), so that a DEM process can send it in
an exchange record; a non-finite value it reports is sent as its kind (:data:`NAN`,
:data:`POS_INF`, :data:`NEG_INF` codes), records carry finite numbers only.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Iterable, Optional

import numpy as np

AXIS_ORDER = {1: 0, 0: 1, 2: 2}
"""The order :func:`bounded_axes` checks the axes in: a particle out in y is named first."""
NAN, POS_INF, NEG_INF = 1e300, 2e300, 3e300
"""How a non-finite component travels in a record (finite values are sent as they are)."""


def bounded_axes(scene) -> list[tuple[int, float, float]]:
    """(axis, lo, hi) of every non-periodic coordinate of the box: y always, x unless periodic,
    z in 3D between walls; a particle outside one has left the box."""
    dom = scene.domain
    out = [(1, 0.0, dom.height_y_m)]
    if not dom.periodic_x:
        out.append((0, 0.0, dom.length_x_m))
    if dom.dimension == "3d" and dom.z_boundary == "walls":
        out.append((2, 0.0, scene.depth_m))
    return out


def _encode(value: np.ndarray) -> np.ndarray:
    v = np.asarray(value, float).copy()
    v[np.isnan(v)] = NAN
    v[np.isposinf(v)] = POS_INF
    v[np.isneginf(v)] = NEG_INF
    return v


def _decode(value: np.ndarray) -> np.ndarray:
    v = np.asarray(value, float).copy()
    v[v == NAN] = np.nan
    v[v == POS_INF] = np.inf
    v[v == NEG_INF] = -np.inf
    return v


@dataclass(frozen=True)
class ParticleCensus:
    count: int = 0
    bad_position_id: int = 0
    """0: none; else the lowest id with a non-finite position"""
    bad_position_count: int = 0
    bad_position_x: float = 0.0
    bad_position_y: float = 0.0
    bad_position_z: float = 0.0
    bad_velocity_id: int = 0
    bad_velocity_count: int = 0
    bad_velocity_x: float = 0.0
    bad_velocity_y: float = 0.0
    bad_velocity_z: float = 0.0
    outside_id: int = 0
    """0: none; else the lowest id outside a bounded axis"""
    outside: int = 0
    outside_axis: int = 0
    outside_value_m: float = 0.0
    fastest_id: int = 0
    max_speed_m_s: float = 0.0
    above_bound: int = 0
    """particles faster than the speed bound the census was taken with"""
    sum_vx_m_s: float = 0.0
    """sum of u_x over the particles: Q = m sum_vx / (L_x depth)"""
    bad_force_id: int = 0
    bad_force_count: int = 0
    bad_force_x: float = 0.0
    bad_force_y: float = 0.0
    bad_force_z: float = 0.0
    abs_force_sum_n: float = 0.0
    """sum over the particles of |F_x| + |F_y| + |F_z|"""

    @classmethod
    def of(cls, ids: np.ndarray, x: np.ndarray, v: np.ndarray, axes: Iterable[tuple[int, float, float]],
           speed_bound_m_s: float, force: Optional[np.ndarray] = None) -> "ParticleCensus":
        """The census of one set of particles (ids any order)."""
        ids = np.asarray(ids, np.int64)
        x, v = np.asarray(x, float), np.asarray(v, float)
        out: dict = {"count": int(ids.size)}
        if ids.size == 0:
            return cls(**out)
        for arr, name in ((x, "position"), (v, "velocity")) + (((force, "force"),) if force is not None else ()):
            if np.isfinite(arr).all():  # the usual case, in one pass
                continue
            bad = ~np.isfinite(arr).all(axis=1)
            if bad.any():
                k = _lowest(ids, bad)
                out.update({f"bad_{name}_id": int(ids[k]), f"bad_{name}_count": int(bad.sum()),
                            f"bad_{name}_x": float(arr[k, 0]), f"bad_{name}_y": float(arr[k, 1]),
                            f"bad_{name}_z": float(arr[k, 2])})
        for axis, lo, hi in axes:
            out_of = (x[:, axis] < lo) | (x[:, axis] > hi)
            if out_of.any():
                k = _lowest(ids, out_of)
                out.update(outside_id=int(ids[k]), outside=int(out_of.sum()), outside_axis=axis,
                           outside_value_m=float(x[k, axis]))
                break
        speed2 = np.einsum("ij,ij->i", v, v)  # squared speeds: no square root of every particle's
        finite = np.isfinite(speed2)
        ranked = speed2 if finite.all() else np.where(finite, speed2, -np.inf)
        k = int(np.argmax(ranked))
        if finite[k]:
            out.update(fastest_id=int(ids[k]), max_speed_m_s=float(np.sqrt(speed2[k])),
                       above_bound=int(np.count_nonzero(ranked > speed_bound_m_s * speed_bound_m_s)))
        out["sum_vx_m_s"] = float(v[:, 0].sum())
        if force is not None:
            out["abs_force_sum_n"] = float(np.abs(force).sum())
        return cls(**out)

    @classmethod
    def combine(cls, parts: Iterable["ParticleCensus"]) -> "ParticleCensus":
        """The census of the union of disjoint sets of particles (one per rank)."""
        parts = list(parts)
        out: dict = {"count": sum(p.count for p in parts),
                     "sum_vx_m_s": sum(p.sum_vx_m_s for p in parts),
                     "abs_force_sum_n": sum(p.abs_force_sum_n for p in parts)}
        for name in ("position", "velocity", "force"):
            hit = [p for p in parts if getattr(p, f"bad_{name}_id")]
            if hit:
                first = min(hit, key=lambda p: getattr(p, f"bad_{name}_id"))
                out.update({f: getattr(first, f) for f in (f"bad_{name}_id", f"bad_{name}_x", f"bad_{name}_y",
                                                           f"bad_{name}_z")})
                out[f"bad_{name}_count"] = sum(getattr(p, f"bad_{name}_count") for p in hit)
        hit = [p for p in parts if p.outside_id]
        if hit:
            first = min(hit, key=lambda p: (AXIS_ORDER[p.outside_axis], p.outside_id))
            out.update(outside_id=first.outside_id, outside_axis=first.outside_axis,
                       outside_value_m=first.outside_value_m, outside=sum(p.outside for p in hit))
        moving = [p for p in parts if p.fastest_id]
        if moving:
            fast = max(moving, key=lambda p: (p.max_speed_m_s, -p.fastest_id))
            out.update(fastest_id=fast.fastest_id, max_speed_m_s=fast.max_speed_m_s,
                       above_bound=sum(p.above_bound for p in moving))
        return cls(**out)

    def to_row(self) -> np.ndarray:
        """The census as :data:`WIDTH` finite floats (non-finite components coded)."""
        return _encode(np.array([float(getattr(self, f.name)) for f in fields(self)]))

    @classmethod
    def from_row(cls, row: np.ndarray) -> "ParticleCensus":
        values = _decode(np.asarray(row, float)[:WIDTH])
        kw = {}
        for f, value in zip(fields(cls), values):
            kw[f.name] = int(value) if f.type in ("int", int) else float(value)
        return cls(**kw)


def _lowest(ids: np.ndarray, mask: np.ndarray) -> int:
    """The index, among the masked particles, of the lowest id."""
    where = np.flatnonzero(mask)
    return int(where[np.argmin(ids[where])])


WIDTH = len(fields(ParticleCensus))
