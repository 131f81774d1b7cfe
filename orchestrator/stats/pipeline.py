"""From a run directory to profiles with uncertainty: the two passes.

1. :func:`sample_run` streams the particle and contact snapshots (and the gas
   time directories) once, reduces each to per-base-bin sums and appends them to
   the HDF5 store. Nothing of a snapshot is kept after its row is written.
2. :func:`analyse` picks a time window (given, or from the steady-state
   detection), finds the bed surface from the window's mean packing, cuts the
   window into bootstrap blocks and reads the stored rows back a chunk at a
   time into per-block sums for each binning. Point estimates use all blocks;
   bootstrap replicates re-weight the blocks. Memory is set by the number of
   blocks and bins, not by the number of snapshots. The result is an
   :class:`~orchestrator.stats.results.Analysis`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import h5py
import numpy as np

from ..errors import ResultReadError
from ..gas.closure import KAPPA as FALLBACK_KAPPA
from ..gas.closure import log_law_kappa
from ..output.contacts import read_contacts
from ..output.particles import read_particles
from ..initial.placement import FROZEN_TYPE, fixed_top_m
from . import balance as bal
from .airstress import air_row, gas_grid
from .loglaw import fit_log_law, fit_log_law_many
from .bootstrap import bands, make_blocks, replicate_weights
from .collisions import collision_level_sums, contact_counts, without_fixed_pairs
from .grid import BaseGrid, Binning, base_grid, equal_binning, fine_binning
from .results import UNITS, Analysis, BalanceRange, Band, BinningResult, Bootstrap, Gas, Levels, LogLaw, Profiles, Series, Steady, SteadySignal, TransportFit, Window
from .record import frozen_mapping
from .reynolds import bulk_density, reynolds_stress
from .rundata import RunData
from .sampling import MOMENTS, K, snapshot_sums
from .steady import detect_steady, integrated_correlation_time
from .store import SampleWriter, iter_rows
from .surface import find_surface
from .transport import fit_exponential, fit_mask, flux_profile
from .velocity import correlation_coefficient, fluctuation_moments, mean_velocity, number_density, solid_fraction

PAPER_BINS = (10, 100)
LOG_LAW_LOWER_D = 3.0
"""the log-law fit starts this many grain diameters (at least 1 mm) above the bed surface"""
LOG_LAW_UPPER = 0.5
"""... and ends at this fraction of the box height (clear of the top boundary)"""
LOG_LAW_DEPTH = 0.2
"""its virtual origin is looked for down to this fraction of the box height below the surface"""


@dataclass(frozen=True)
class Options:
    bins: int = 100
    replicates: int = 1000
    seed: int = 0
    fine_above_diameters: float = 30.0  # fine grid: from the bottom to surface + this many diameters
    min_fit_samples: int = 10
    chunk_replicates: int = 250
    extra_bins: tuple[int, ...] = field(default_factory=tuple)

    @property
    def equal_bins(self) -> tuple[int, ...]:
        return tuple(sorted({*PAPER_BINS, self.bins, *self.extra_bins}))


def grid_for(run: RunData, opts: Options) -> BaseGrid:
    sc = run.scene
    return base_grid(sc.domain.height_y_m, sc.particles.diameter_m, opts.equal_bins)


def geometry(run: RunData) -> dict:
    sc = run.scene
    return {
        "diameter_m": sc.particles.diameter_m,
        "length_x_m": sc.domain.length_x_m,
        "depth_m": sc.depth_m,
        "area_m2": run.area_m2,
        "fixed_top_m": fixed_top_m(sc),
    }


# ---------------------------------------------------------------------------- pass 1
def sample_run(run: RunData, store_path: Path, grid: BaseGrid, progress=None) -> Path:
    sc = run.scene
    d = sc.particles.diameter_m
    levels = grid.edges
    with SampleWriter(store_path, grid, run.record, geometry(run)) as w:
        for i, snap in enumerate(run.snapshots):
            frame = read_particles(snap.particles, snap.step)
            sums = snapshot_sums(frame, grid)
            fixed = frame.id[frame.types == FROZEN_TYPE]
            del frame
            mid = cf = cc = None
            if snap.contacts is not None:
                contacts = without_fixed_pairs(read_contacts(snap.contacts), fixed)
                mid = contact_counts(contacts, levels)
                cf, cc = collision_level_sums(contacts, levels, d)
                del contacts
            w.append(snap.time_s, snap.step, sums, mid, cf, cc)
            if progress:
                progress(i + 1, len(run.snapshots))
        if run.has_gas:
            gg = gas_grid(sc)
            for t, tdir in run.gas_times:
                w.append_gas(air_row(tdir, t, sc, gg), gg.y_centres, gg.y_faces)
    return Path(store_path)


# ---------------------------------------------------------------------------- pass 2
def _level_average(b: Binning, edge_values: np.ndarray) -> np.ndarray:
    """Mean over each bin's height of a quantity given at the base edges (trapezoid rule), last axis."""
    e = np.asarray(edge_values)
    c = np.concatenate([np.zeros(e.shape[:-1] + (1,)), np.cumsum(e, axis=-1)], axis=-1)  # c[j] = sum e[:j]
    inner = c[..., b.stop + 1] - c[..., b.start]  # sum e[start..stop]
    ends = 0.5 * (e[..., b.start] + e[..., b.stop])
    return (inner - ends) / (b.stop - b.start)


class _BlockSums:
    """Per-block sums of one binning."""

    def __init__(self, b: Binning, nblocks: int):
        self.b = b
        nb = b.size
        self.mom = np.zeros((nblocks, nb, len(MOMENTS)))
        self.mid = np.zeros((nblocks, nb))
        self.coll_f = np.zeros((nblocks, nb))  # bin-averaged sum of f_x
        self.coll_c = np.zeros((nblocks, nb))


def _weighted(w: np.ndarray, a: np.ndarray) -> np.ndarray:
    return np.tensordot(w, a, axes=(1, 0))


def _profile_stats(S, ns, nc, mid, cf, cc, air_c, vol_bin, area):
    """Every profile of a binning from (replicate) sums; arrays have a leading replicate axis."""
    f = fluctuation_moments(S)
    ub, vb = mean_velocity(S)
    with np.errstate(invalid="ignore", divide="ignore"):
        ncs = np.where(nc > 0, nc, np.nan)[:, None]
        coll = cf / (ncs * area)
        freq = mid / ncs
    out = {
        "samples": S[..., K["n"]],
        "number_density": number_density(S, ns, vol_bin),
        "solid_fraction": solid_fraction(S, ns, vol_bin),
        "u_mean": ub,
        "v_mean": vb,
        "uu": f["uu"],
        "vv": f["vv"],
        "uv": f["uv"],
        "C": correlation_coefficient(S),
        "rho_m": bulk_density(S, ns, vol_bin),
        "reynolds_stress": reynolds_stress(S, ns, vol_bin),
        "q": flux_profile(S, ns, vol_bin),
        "collision_frequency": freq,
        "collision_stress": coll,
        "collision_samples": cc,
    }
    if air_c is not None:
        out["air_stress"] = air_c
        out["air_plus_reynolds"] = air_c + out["reynolds_stress"]
        out["total_stress"] = bal.total_stress(air_c, out["reynolds_stress"], np.nan_to_num(coll))
    else:
        out["reynolds_plus_collision"] = out["reynolds_stress"] + np.nan_to_num(coll)
    return out


def _interp_rows(x_new: np.ndarray, x: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """np.interp of every row of ``rows`` (R, n) at x_new (clamped at the ends)."""
    j = np.clip(np.searchsorted(x, x_new) - 1, 0, x.size - 2)
    w = np.clip((x_new - x[j]) / (x[j + 1] - x[j]), 0.0, 1.0)
    return rows[:, j] * (1 - w) + rows[:, j + 1] * w


@dataclass(frozen=True)
class StoreSeries:
    """The per-snapshot series of the store: time, transport rate Q, mean height, contacts present."""

    t: np.ndarray
    Q: np.ndarray
    ycm: np.ndarray
    has_c: np.ndarray


@dataclass(frozen=True)
class WindowChoice:
    """The time window the statistics average over, and the steady-state detection behind it."""

    t0: float
    t1: float
    source: str
    rows: np.ndarray
    """the snapshot rows inside the window"""
    eps: float
    """the tolerance of the window's edges"""
    steady_q: object
    steady_y: object
    t_ss: float
    reached: bool


@dataclass(frozen=True)
class Accumulated:
    """The window cut into bootstrap blocks, and the per-block sums of every binning."""

    blocks: object
    nblocks: int
    tau: float
    dt: float
    surface: object
    ns_b: np.ndarray
    nc_b: np.ndarray
    q_b: np.ndarray
    acc: dict
    """binning name -> _BlockSums"""
    lev_f: np.ndarray
    lev_c: np.ndarray
    nlev: int
    gas: Optional[dict]


def analyse(store_path: Path, run: RunData, window: Optional[Sequence[float]] = None, opts: Options = Options(),
            binnings: Optional[Sequence[int]] = None, fine: bool = True) -> Analysis:
    """The statistics of a sampled run: choose the window, accumulate per block, assemble the result."""
    with h5py.File(store_path, "r") as h5:
        gattrs = h5["grid"].attrs
        grid = BaseGrid(float(gattrs["height_m"]), int(gattrs["bins"]))
        series = read_series(h5["samples"], run.area_m2)
        win = choose_window(series, window)
        sums = accumulate(h5, grid, series, win, run, opts, binnings, fine)
    return assemble(run, grid, series, win, sums, opts, fine)


def read_series(s, area: float) -> StoreSeries:
    return StoreSeries(t=s["time_s"][:], Q=s["flux_total"][:] / area, ycm=s["y_mean"][:], has_c=s["has_contacts"][:] > 0)


def choose_window(series: StoreSeries, window: Optional[Sequence[float]] = None) -> WindowChoice:
    """The given window, else from the detected steady state, else the last half of the run."""
    t, Q, ycm = series.t, series.Q, series.ycm
    st_q = detect_steady(t, Q, "Q")
    st_y = detect_steady(t, ycm, "y_cm")
    reached = st_q.reached and st_y.reached
    t_ss = max(st_q.time_s, st_y.time_s) if reached else float("nan")
    if window is None:
        t0 = t_ss if reached else float(t[t.size // 2])
        t1 = float(t[-1])
        if reached:
            window_source = "steady state detected"
        else:
            why = "; ".join(f"{st.signal}: {st.reason}" for st in (st_q, st_y) if not st.reached)
            window_source = f"last half of the run (steady state not detected: {why})"
    else:
        t0, t1 = float(window[0]), float(window[1])
        window_source = "given"
    eps = 1e-9 * max(1.0, abs(t1))
    rows = np.nonzero((t >= t0 - eps) & (t <= t1 + eps))[0]
    if rows.size < 2:
        raise ResultReadError(
            f"window [{t0:g}, {t1:g}] s holds {rows.size} particle snapshot(s); at least 2 are needed"
            f" (snapshots span {t[0]:g} to {t[-1]:g} s)"
        )
    return WindowChoice(t0, t1, window_source, rows, eps, st_q, st_y, t_ss, reached)


def accumulate(h5, grid: BaseGrid, series: StoreSeries, win: WindowChoice, run: RunData, opts: Options,
               binnings: Optional[Sequence[int]], fine: bool) -> Accumulated:
    """Bootstrap blocks of the window, the bed surface, and every stored row summed per block."""
    sc = run.scene
    d = sc.particles.diameter_m
    depth = sc.depth_m
    lx = sc.domain.length_x_m
    s = h5["samples"]
    t, Q, has_c = series.t, series.Q, series.has_c
    rows, t0, t1, eps = win.rows, win.t0, win.t1, win.eps
    tw = t[rows]
    dt = float(np.median(np.diff(tw)))
    tau = integrated_correlation_time(Q[rows], dt)
    blocks = make_blocks(tw, tau)
    blk = blocks.block_of(tw)
    nblocks = blocks.count

    # surface from the window's mean packing
    vol = np.zeros(grid.bins)
    for _, vals in iter_rows(s["moments"]["vol"], rows):
        vol += vals.sum(axis=0)
    surface = find_surface(grid, vol, rows.size, lx, depth, d)
    y_s = surface.height_m

    ns_b = np.bincount(blk, minlength=nblocks).astype(float)
    nc_b = np.bincount(blk, weights=has_c[rows].astype(float), minlength=nblocks)
    q_b = np.bincount(blk, weights=Q[rows], minlength=nblocks)

    eq = sorted(set(binnings if binnings is not None else opts.equal_bins))
    bins_list = [equal_binning(grid, n) for n in eq]
    if fine:
        bins_list.append(fine_binning(grid, y_s + opts.fine_above_diameters * d))
    acc = {b.name: _BlockSums(b, nblocks) for b in bins_list}
    fine_b = acc["fine"].b if fine else None
    nlev = fine_b.stop[-1] + 1 if fine else 0
    lev_f = np.zeros((nblocks, nlev))
    lev_c = np.zeros((nblocks, nlev))

    for k, name in enumerate(MOMENTS):
        for idx, vals in iter_rows(s["moments"][name], rows):
            bi = blk[np.searchsorted(rows, idx)]
            for a in acc.values():
                np.add.at(a.mom[:, :, k], bi, a.b.aggregate(vals, axis=1))
    crow = rows[has_c[rows]]
    if crow.size:
        for idx, vals in iter_rows(s["contact_mid"], crow):
            bi = blk[np.searchsorted(rows, idx)]
            for a in acc.values():
                np.add.at(a.mid, bi, a.b.aggregate(vals, axis=1))
        for ds, target in (("coll_force", "coll_f"), ("coll_count", "coll_c")):
            for idx, vals in iter_rows(s[ds], crow):
                bi = blk[np.searchsorted(rows, idx)]
                for a in acc.values():
                    np.add.at(getattr(a, target), bi, _level_average(a.b, vals))
                if fine:
                    np.add.at(lev_f if target == "coll_f" else lev_c, bi, vals[:, :nlev])

    gas = None
    if "gas" in h5:
        g = h5["gas"]
        gt = g["time_s"][:]
        gsel = np.nonzero((gt >= t0 - eps) & (gt <= t1 + eps))[0]
        if gsel.size:
            gb = blocks.block_of(gt[gsel])
            block_sums = {}
            for ds in ("tau_faces", "u_rows"):  # a chunk of gas rows at a time, summed per block
                acc_g = np.zeros((nblocks, g[ds].shape[1]))
                for idx, vals in iter_rows(g[ds], gsel):
                    np.add.at(acc_g, gb[np.searchsorted(gsel, idx)], vals)
                block_sums[ds] = acc_g
            gas = {
                "y_faces": g["y_faces"][:],
                "y_centres": g["y_centres"][:],
                "tau_b": block_sums["tau_faces"],
                "u_b": block_sums["u_rows"],
                "n_b": np.bincount(gb, minlength=nblocks).astype(float),
                "times": gsel.size,
                "viscosity_source": str(g.attrs.get("viscosity_source", "")),
                "alpha_source": str(g.attrs.get("alpha_source", "")),
            }
    return Accumulated(blocks, nblocks, tau, dt, surface, ns_b, nc_b, q_b, acc, lev_f, lev_c, nlev, gas)


def assemble(run: RunData, grid: BaseGrid, series: StoreSeries, win: WindowChoice, sums: Accumulated, opts: Options,
             fine: bool) -> Analysis:
    """Point estimates from all blocks and bootstrap bands from re-weighted blocks, as one result."""
    sc = run.scene
    d = sc.particles.diameter_m
    area = run.area_m2
    depth = sc.depth_m
    lx = sc.domain.length_x_m
    t, Q, ycm, has_c = series.t, series.Q, series.ycm, series.has_c
    rows, t0, t1, window_source = win.rows, win.t0, win.t1, win.source
    st_q, st_y, t_ss, reached = win.steady_q, win.steady_y, win.t_ss, win.reached
    blocks, nblocks, tau, dt, surface = sums.blocks, sums.nblocks, sums.tau, sums.dt, sums.surface
    y_s = surface.height_m
    ns_b, nc_b, q_b, acc, gas = sums.ns_b, sums.nc_b, sums.q_b, sums.acc, sums.gas
    lev_f, lev_c, nlev = sums.lev_f, sums.lev_c, sums.nlev

    # a single block leaves nothing to resample: NaN weights make every band NaN (reported, not hidden)
    weights = replicate_weights(nblocks, opts.replicates, opts.seed) if nblocks > 1 else np.full((1, nblocks), np.nan)
    point_w = np.ones((1, nblocks))
    imposed = sc.gas.shear_stress_pa if sc.gas is not None else None

    def gas_mean(w):
        if gas is None:
            return None, None
        with np.errstate(invalid="ignore", divide="ignore"):
            n = _weighted(w, gas["n_b"])[:, None]
            return _weighted(w, gas["tau_b"]) / n, _weighted(w, gas["u_b"]) / n

    def binning_stats(a: _BlockSums, w):
        S = _weighted(w, a.mom)
        air_c = None
        tau_g, _ = gas_mean(w)
        if tau_g is not None:
            air_c = _interp_rows(a.b.centre_m, gas["y_faces"], tau_g)
        return _profile_stats(S, _weighted(w, ns_b), _weighted(w, nc_b), _weighted(w, a.mid),
                              _weighted(w, a.coll_f), _weighted(w, a.coll_c), air_c,
                              lx * a.b.width_m * depth, area)

    def chunks():
        for c in range(0, weights.shape[0], opts.chunk_replicates):
            yield weights[c:c + opts.chunk_replicates]

    window_rec = Window(t0_s=t0, t1_s=t1, source=window_source, snapshots=int(rows.size),
                        contact_snapshots=int(has_c[rows].sum()), gas_times=int(gas["times"]) if gas else 0)
    steady = Steady(time_s=t_ss, reached=bool(reached), Q=SteadySignal.from_dict(st_q.as_dict()),
                    y_cm=SteadySignal.from_dict(st_y.as_dict()), method=st_q.as_dict()["method"])
    boot = Bootstrap(length_snapshots=blocks.length, count=nblocks, correlation_time_s=tau, snapshot_interval_s=dt,
                     replicates=int(weights.shape[0]) if nblocks > 1 else 0, warning=blocks.warning,
                     method="non-overlapping block bootstrap over time")
    q_rep = _weighted(weights, q_b) / _weighted(weights, ns_b)
    q_mean = _scalar_band(float(Q[rows].mean()), q_rep, "kg/(m s)")

    main = f"bins{opts.bins}"
    fit_out = None
    binning_recs: dict[str, BinningResult] = {}
    for name, a in acc.items():
        point = binning_stats(a, point_w)
        reps: dict[str, list] = {k: [] for k in point}
        fits = []
        for w in chunks():
            st = binning_stats(a, w)
            for k, v in st.items():
                reps[k].append(v)
        height_m, height_lower_m = a.b.centre_m - y_s, a.b.lower_m - y_s
        profiles = {}
        for k, v in point.items():
            r = np.concatenate(reps[k], axis=0)
            profiles[k] = Band(v[0], UNITS[k], **bands(r))
            reps[k] = r
        # exponential fit of q on the main binning
        if name == main:
            mask = fit_mask(height_lower_m, point["samples"][0], opts.min_fit_samples)
            f0 = fit_exponential(height_m, point["q"][0], point["samples"][0], mask)
            for r in range(reps["q"].shape[0]):
                fr = fit_exponential(height_m, reps["q"][r], reps["samples"][r], mask)
                fits.append((fr.q0, fr.lam_m))
            fits = np.asarray(fits) if fits else np.full((1, 2), np.nan)
            fit_out = dict(
                binning=name,
                q0=_scalar_band(f0.q0, fits[:, 0], "kg/(m2 s)"),
                lambda_m=_scalar_band(f0.lam_m, fits[:, 1], "m"),
                bins_used=f0.bins_used, h_min_m=f0.h_min_m, h_max_m=f0.h_max_m,
                replicates_failed=int(np.sum(~np.isfinite(fits[:, 1]))),
                method="weighted least squares of ln q on h over bins with lower edge above the surface,"
                       f" >= {opts.min_fit_samples} samples and q > 0 (weights: sample counts)",
                ok=bool(f0.ok),
                min_samples=int(opts.min_fit_samples),
            )
        # stress balance
        balance = None
        if imposed is not None and "total_stress" in point:
            ranges = bal.balance_ranges(a.b.centre_m, height_m, d)
            bsum = {}
            for rname, mask in ranges.items():
                mx0, rms0 = bal.residual_summary(point["total_stress"], imposed, mask)
                mx, rms = bal.residual_summary(reps["total_stress"], imposed, mask)
                bsum[rname] = BalanceRange(_scalar_band(float(mx0[0]), mx), _scalar_band(float(rms0[0]), rms),
                                           int(np.sum(mask)))
            balance = frozen_mapping(bsum)
            profiles["residual"] = Band(point["total_stress"][0] - imposed, "Pa", **bands(reps["total_stress"] - imposed))
        binning_recs[name] = BinningResult(
            label=a.b.label, lower_m=a.b.lower_m, upper_m=a.b.upper_m, centre_m=a.b.centre_m,
            height_m=height_m, height_lower_m=height_lower_m, bin_volume_m3=lx * a.b.width_m * depth,
            profiles=Profiles(**profiles), balance=balance)

    levels_rec = None
    if fine:
        with np.errstate(invalid="ignore", divide="ignore"):
            ncp = nc_b.sum()
            lev_point = lev_f.sum(axis=0) / (ncp * area) if ncp > 0 else np.full(nlev, np.nan)
            lev_reps = []
            for w in chunks():
                lev_reps.append(_weighted(w, lev_f) / (_weighted(w, nc_b)[:, None] * area))
        levels = np.arange(nlev) * grid.width_m
        levels_rec = Levels(y_m=levels, height_m=levels - y_s, samples=lev_c.sum(axis=0),
                            collision_stress=Band(lev_point, "Pa", **bands(np.concatenate(lev_reps, axis=0))))

    if gas is not None:
        tau_p, u_p = gas_mean(point_w)
        tau_r = np.concatenate([gas_mean(w)[0] for w in chunks()], axis=0)
        u_r = np.concatenate([gas_mean(w)[1] for w in chunks()], axis=0)
        gas_rec = Gas(
            present=True, times=int(gas["times"]),
            viscosity_source=gas["viscosity_source"], alpha_source=gas["alpha_source"],
            y_faces_m=gas["y_faces"], height_faces_m=gas["y_faces"] - y_s,
            y_centres_m=gas["y_centres"], height_centres_m=gas["y_centres"] - y_s,
            air_stress=Band(tau_p[0], "Pa", **bands(tau_r)),
            u_mean=Band(u_p[0], "m/s", **bands(u_r)),
            imposed_pa=imposed,
            log_law=_log_law(sc, gas["y_centres"], u_p[0], u_r, y_s),
        )
    else:
        reason = run.gas_reason or "no gas time directory inside the window"
        gas_rec = Gas(present=False, reason=reason, imposed_pa=imposed)
    fit_rec = None
    if fit_out is not None:
        if not (q_mean.p2_5 > 0):
            fit_out["note"] = ("mean Q is not positive beyond its 95 % band: there is no significant transport,"
                               " the fit describes noise")
        fit_rec = TransportFit(**fit_out)
    return Analysis(window=window_rec, steady=steady, blocks=boot, surface=surface,
                    series=Series(time_s=t, Q=Q, y_cm=ycm), binnings=binning_recs, Q_mean=q_mean,
                    levels=levels_rec, gas=gas_rec, fit=fit_rec)


def log_law_kappa_for(turbulence: str) -> tuple[float, str]:
    """The von Karman constant the wind's log-law fit uses under a closure, and where it comes from."""
    kappa = log_law_kappa(turbulence)
    if kappa is not None:
        return float(kappa), f"the log layer of the {turbulence!r} closure (orchestrator.gas.closure.log_law_kappa)"
    return float(FALLBACK_KAPPA), (f"the {turbulence!r} closure has no log layer: fallback kappa = {FALLBACK_KAPPA:g}"
                                   " (the clear-air value), so u* is only indicative")


def _log_law(sc, y_centres: np.ndarray, u_point: np.ndarray, u_reps: np.ndarray, y_s: float) -> LogLaw:
    """The window-mean wind above the bed as a log law, with bootstrap bands (stats.loglaw)."""
    d, height = sc.particles.diameter_m, sc.domain.height_y_m
    lower, upper, depth = max(LOG_LAW_LOWER_D * d, 1e-3), LOG_LAW_UPPER * height, LOG_LAW_DEPTH * height
    turbulence = sc.gas.turbulence
    kappa, kappa_source = log_law_kappa_for(turbulence)
    f0 = fit_log_law(y_centres, u_point, y_s, lower, upper, depth, kappa=kappa)
    (us_r, z0_r, dep_r, _), _, _ = fit_log_law_many(y_centres, u_reps, y_s, lower, upper, depth, kappa=kappa)
    imposed = sc.gas.shear_stress_pa
    return LogLaw(
        u_star_m_s=_scalar_band(f0.u_star_m_s, us_r, "m/s"),
        z0_m=_scalar_band(f0.z0_m, z0_r, "m"),
        origin_depth_m=_scalar_band(f0.origin_depth_m, dep_r, "m"),
        rms_m_s=f0.rms_m_s, rows=f0.rows, y_min_m=f0.y_min_m, y_max_m=f0.y_max_m,
        imposed_u_star_m_s=float(np.sqrt(imposed / sc.gas.density_kg_m3)) if imposed is not None else None,
        nikuradse_z0_m=d / 30.0,
        kappa=kappa,
        kappa_source=kappa_source,
        turbulence=turbulence,
        method=f"U = (u*/kappa) ln((y - y0)/z0), kappa = {kappa:.4g} from {kappa_source}; least squares over the"
               f" gas rows from {lower * 1e3:.3g} mm above the surface to {upper * 1e3:.3g} mm; y0 scanned from"
               f" the surface down {depth * 1e3:.3g} mm",
    )


def _scalar_band(value: float, reps: np.ndarray, unit: Optional[str] = None) -> Band:
    """A number with the bands of its replicates (unit None: the dict form has no unit)."""
    b = bands(np.asarray(reps, dtype=float)[:, None])
    return Band(value, unit, **{k: float(v[0]) for k, v in b.items()})
