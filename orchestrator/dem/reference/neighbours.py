"""Neighbour pairs in O(N): a cell grid over the particles and their periodic ghosts.

Periodic directions are handled as LAMMPS does, with ghost copies of the particles
within one cutoff of a periodic face (corner ghosts included, one dimension after the
other). The grid is then non-periodic: it spans the bounding box of particles and
ghosts with cells at least one cutoff wide, the points are sorted by cell, and a half
stencil (the cell itself plus half its neighbours) gives every unordered pair of points
exactly once. All of it is array operations; no Python loop runs over particles.

A pair is ``(i, j, shift)`` with ``i < j`` original indices: particle ``j`` interacts
through its image at ``x_j + shift * L`` (``shift`` integer per dimension, mostly 0),
so the separation is ``x_i - x_j - shift * L``.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np


@dataclass(frozen=True)
class PairList:
    i: np.ndarray  # (P,) int64, i < j
    j: np.ndarray  # (P,) int64
    shift: np.ndarray  # (D, P) int8 image of j
    key: np.ndarray  # (P,) int64 sorted: (i * N + j) * 3**D + shift code

    @property
    def count(self) -> int:
        return int(self.i.size)


def shift_code(shift: np.ndarray) -> np.ndarray:
    """Shifts in {-1, 0, 1} per dimension -> one integer in [0, 3**D)."""
    d = shift.shape[0]
    code = np.zeros(shift.shape[1], dtype=np.int64)
    for k in range(d):
        code += (shift[k].astype(np.int64) + 1) * 3**k
    return code


def pair_keys(i: np.ndarray, j: np.ndarray, shift: np.ndarray, n: int) -> np.ndarray:
    return (i.astype(np.int64) * n + j) * 3 ** shift.shape[0] + shift_code(shift)


def _ghosts(x: np.ndarray, lengths: np.ndarray, periodic, cutoff: float):
    """Points (D, M): originals first, then ghosts; their original index and image shift."""
    d, n = x.shape
    pts = x
    orig = np.arange(n, dtype=np.int64)
    shift = np.zeros((d, n), dtype=np.int8)
    for k in range(d):
        if not periodic[k]:
            continue
        L = lengths[k]
        c = pts[k]
        lo = np.flatnonzero(c < cutoff)
        hi = np.flatnonzero(c >= L - cutoff)
        if lo.size == 0 and hi.size == 0:
            continue
        add_pts = [pts[:, lo].copy(), pts[:, hi].copy()]
        add_pts[0][k] += L
        add_pts[1][k] -= L
        add_shift = [shift[:, lo].copy(), shift[:, hi].copy()]
        add_shift[0][k] += 1
        add_shift[1][k] -= 1
        pts = np.concatenate([pts] + add_pts, axis=1)
        orig = np.concatenate([orig, orig[lo], orig[hi]])
        shift = np.concatenate([shift] + add_shift, axis=1)
    return pts, orig, shift


def _half_stencil(d: int):
    """Cell offsets covering each unordered pair of cells once; (0, ..., 0) first.

    An offset is kept when its last non-zero component is positive, so exactly one
    of ``o`` and ``-o`` is in the list.
    """
    half = [o for o in product((-1, 0, 1), repeat=d) if o[::-1] > (0,) * d]
    return [(0,) * d] + half


def _ragged_arange(starts: np.ndarray, lengths: np.ndarray):
    """Concatenation of arange(s, s + l) for each (s, l), and the row each came from."""
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    rows = np.repeat(np.arange(lengths.size, dtype=np.int64), lengths)
    first = np.cumsum(lengths) - lengths  # start of each row in the output
    idx = np.arange(total, dtype=np.int64) - first[rows] + starts[rows]
    return idx, rows


@dataclass(frozen=True)
class _Cells:
    """Points binned into a non-periodic grid of cells one cutoff wide, and sorted by cell."""

    nc: np.ndarray  # (D,) cells per dimension
    strides: np.ndarray  # (D,) linear cell id = sum of cell coordinate * stride
    order: np.ndarray  # (M,) point at each sorted position
    cid_s: np.ndarray  # (M,) cell id at each sorted position (non-decreasing)
    ic_s: np.ndarray  # (D, M) cell coordinates at each sorted position
    start: np.ndarray | None  # (ncell + 1,) first sorted position of each cell; None: search cid_s

    def span(self, ncid: np.ndarray):
        """First and one-past-last sorted positions of the points in each of the cells ``ncid``."""
        if self.start is not None:
            return self.start[ncid], self.start[ncid + 1]
        return np.searchsorted(self.cid_s, ncid, side="left"), np.searchsorted(self.cid_s, ncid, side="right")


def _bin_points(pts: np.ndarray, cell: float) -> _Cells:
    """Bin the points (D, M) into cells of side ``cell`` over their bounding box and sort them by cell.

    The stable sort keeps points of one cell in index order, which fixes the order of the pairs.
    A table of cell starts is built when the grid is not much larger than the point count;
    a sparse grid (few points in a large box) searches the sorted cell ids instead.
    """
    d, m = pts.shape
    lo = pts.min(axis=1)
    ic = np.floor((pts - lo[:, None]) / cell).astype(np.int64)
    nc = ic.max(axis=1) + 1
    strides = np.ones(d, dtype=np.int64)
    for k in range(1, d):
        strides[k] = strides[k - 1] * nc[k - 1]
    cid = (ic * strides[:, None]).sum(axis=0)
    order = np.argsort(cid, kind="stable")
    cid_s = cid[order]
    ncell = int(np.prod(nc))
    start = None
    if ncell <= 4 * m + 1024:
        start = np.zeros(ncell + 1, dtype=np.int64)
        np.cumsum(np.bincount(cid_s, minlength=ncell), out=start[1:])
    return _Cells(nc=nc, strides=strides, order=order, cid_s=cid_s, ic_s=ic[:, order], start=start)


def _candidates(cells: _Cells, off: tuple):
    """Points (pa, pb) of every pair whose cells differ by the stencil offset ``off``; None if there are none.

    Within one cell (zero offset) only later points are taken, so each pair of the cell comes once.
    """
    off_a = np.asarray(off, dtype=np.int64)
    nb = cells.ic_s + off_a[:, None]
    ok = np.all((nb >= 0) & (nb < cells.nc[:, None]), axis=0)
    if not ok.any():
        return None
    a_rows = np.arange(cells.order.size, dtype=np.int64)[ok]
    ncid = (nb[:, ok] * cells.strides[:, None]).sum(axis=0)
    b_lo, b_hi = cells.span(ncid)
    if not any(off):
        b_lo = a_rows + 1
    lens = np.maximum(b_hi - b_lo, 0)
    b, rows = _ragged_arange(b_lo, lens)
    if b.size == 0:
        return None
    return cells.order[a_rows[rows]], cells.order[b]


def _counted_once(pa: np.ndarray, pb: np.ndarray, oa: np.ndarray, ob: np.ndarray, n: int) -> np.ndarray:
    """Which point pairs stand for a particle pair, so each particle pair is counted once.

    Two originals: always. An original and a ghost: only when the original has the smaller index
    (the same pair is also met from the other particle's ghost). Two ghosts, or a particle and
    its own image: never.
    """
    a_orig = pa < n
    b_orig = pb < n
    keep = (a_orig & b_orig) | (a_orig & ~b_orig & (oa < ob)) | (~a_orig & b_orig & (ob < oa))
    keep &= oa != ob
    return keep


def _oriented(pa: np.ndarray, pb: np.ndarray, oa: np.ndarray, ob: np.ndarray, gshift: np.ndarray):
    """Pairs as (i, j, shift) with i < j: the interaction is x[oa] - (x[ob] + s L), s = shift(pb) - shift(pa).

    Swapping the two particles negates the shift.
    """
    s = gshift[:, pb].astype(np.int8) - gshift[:, pa].astype(np.int8)
    flip = oa > ob
    i = np.where(flip, ob, oa)
    j = np.where(flip, oa, ob)
    s = np.where(flip[None, :], -s, s).astype(np.int8)
    return i, j, s


def _offset_pairs(pts: np.ndarray, orig: np.ndarray, gshift: np.ndarray, n: int, cells: _Cells, off: tuple,
                  cut2: float):
    """The particle pairs (i, j, shift) within the cutoff among the points of cells ``off`` apart; None if none."""
    cand = _candidates(cells, off)
    if cand is None:
        return None
    pa, pb = cand
    oa, ob = orig[pa], orig[pb]
    keep = _counted_once(pa, pb, oa, ob, n)
    if not keep.any():
        return None
    pa, pb, oa, ob = pa[keep], pb[keep], oa[keep], ob[keep]
    dx = pts[:, pa] - pts[:, pb]
    close = np.einsum("ij,ij->j", dx, dx) <= cut2
    pa, pb, oa, ob = pa[close], pb[close], oa[close], ob[close]
    return _oriented(pa, pb, oa, ob, gshift)


def _sorted_pairs(found: list, d: int, n: int) -> PairList:
    """The pairs found for every offset, joined and sorted by key (a fixed order whatever the search order)."""
    if found:
        i = np.concatenate([f[0] for f in found])
        j = np.concatenate([f[1] for f in found])
        s = np.concatenate([f[2] for f in found], axis=1)
    else:
        i = np.zeros(0, dtype=np.int64)
        j = np.zeros(0, dtype=np.int64)
        s = np.zeros((d, 0), dtype=np.int8)
    key = pair_keys(i, j, s, n)
    srt = np.argsort(key, kind="stable")
    return PairList(i=i[srt], j=j[srt], shift=s[:, srt], key=key[srt])


def build_pairs(x: np.ndarray, lengths, periodic, cutoff: float) -> PairList:
    """All pairs closer than ``cutoff`` (centre distance), periodic images included.

    ``x`` is (D, N) with D = 2 or 3; ``lengths`` the box lengths (used only along
    periodic directions, where coordinates must lie in [0, L)); ``periodic`` one flag
    per dimension. The cutoff must not exceed half of any periodic length for the
    ghost construction to find every image; the scene guarantees L >= 2 d > cutoff.

    Steps: ghosts across the periodic faces, cells over particles and ghosts, then for
    each offset of the half stencil the candidate pairs, kept once and within the cutoff.
    """
    x = np.asarray(x, dtype=float)
    d, n = x.shape
    lengths = np.asarray(lengths, dtype=float)
    if n < 2:
        empty = np.zeros(0, dtype=np.int64)
        return PairList(i=empty, j=empty.copy(), shift=np.zeros((d, 0), dtype=np.int8), key=empty.copy())
    pts, orig, gshift = _ghosts(x, lengths, periodic, cutoff)
    cells = _bin_points(pts, cutoff)
    cut2 = cutoff * cutoff
    found = []
    for off in _half_stencil(d):
        pairs = _offset_pairs(pts, orig, gshift, n, cells, off, cut2)
        if pairs is not None:
            found.append(pairs)
    return _sorted_pairs(found, d, n)


def brute_force_pairs(x: np.ndarray, lengths, periodic, cutoff: float) -> PairList:
    """O(N^2) reference of :func:`build_pairs` (tests, tiny systems)."""
    x = np.asarray(x, dtype=float)
    d, n = x.shape
    lengths = np.asarray(lengths, dtype=float)
    ranges = [(-1, 0, 1) if periodic[k] else (0,) for k in range(d)]
    out_i, out_j, out_s = [], [], []
    ii, jj = np.triu_indices(n, k=1)
    for sh in product(*ranges):
        sv = np.asarray(sh, dtype=float) * lengths
        dx = x[:, ii] - x[:, jj] - sv[:, None]
        close = np.einsum("ij,ij->j", dx, dx) <= cutoff * cutoff
        out_i.append(ii[close])
        out_j.append(jj[close])
        out_s.append(np.repeat(np.asarray(sh, dtype=np.int8)[:, None], int(close.sum()), axis=1))
    i = np.concatenate(out_i).astype(np.int64)
    j = np.concatenate(out_j).astype(np.int64)
    s = np.concatenate(out_s, axis=1)
    key = pair_keys(i, j, s, n)
    srt = np.argsort(key, kind="stable")
    return PairList(i=i[srt], j=j[srt], shift=s[:, srt], key=key[srt])
