"""One instant of a run as a picture: grains to scale over the gas speed, in a crop that holds them.

The grains are discs of their real radius coloured by speed (frozen bed grains grey), drawn over
|U| of the nearest gas time on the real, graded cells (log colour scale), with the bed surface of
:func:`orchestrator.stats.bed.measure_bed`, a scale bar and the crop stated under the axes. A 3D slab is
seen from the side: every grain projected on x-y (nearest last), |U| averaged over z.

The crop runs from the floor to ``CROP_FACTOR`` times the 99.5th percentile of the grain heights
plus ``CROP_GRAINS`` diameters (at least ``CROP_MIN_M``, at most the box), and along x to at most
``MAX_ASPECT`` times its height. A :class:`Picture` keeps its figure and redraws it per snapshot,
so a movie draws every frame on the same figure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Optional, Sequence

import numpy as np

from ..stats.bed import measure_bed
from ..gas.foam_case import FoamCase
from ..inputs.mesh import block_mesh
from ..output.particles import ParticleFrame, read_particles
from ..stats.rundata import RunData

CROP_QUANTILE = 99.5
CROP_FACTOR = 1.2
CROP_GRAINS = 5
CROP_MIN_M = 5e-3
MAX_ASPECT = 5.0
SPEED_FLOOR_M_S = 0.01  # colour scale top (grains and gas) when nothing moves
GAS_DECADES = 3.0  # |U| colour scale: its maximum down to 10**-GAS_DECADES of it
FROZEN = 2
FROZEN_GREY = (0.62, 0.62, 0.62, 1.0)
BED_LINE = (0.0, 0.69, 0.31)
GRAIN_CMAP = "inferno"
GAS_CMAP = "Blues"
DPI = 100
AXES_MAX_PX = (1400, 900)
CAPTION_LINE_PX = 15
CAPTION_CHAR_PX = 6.8  # mean width of a 9 pt character at DPI


@dataclass(frozen=True)
class Crop:
    """The part of the box drawn, in metres: x0..x1 and the floor to top."""

    x0: float
    x1: float
    top: float
    box_x: float
    box_y: float
    quantile_m: float  # the grain height the crop was made from
    over: str = ""  # which snapshots that height is of, for the caption

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    def caption(self) -> str:
        mm = 1e3
        x = "the whole length" if self.width >= self.box_x else f"x {self.x0 * mm:g}-{self.x1 * mm:.3g} mm"
        return (f"crop: {x} of {self.box_x * mm:g} mm, y 0-{self.top * mm:.3g} mm of {self.box_y * mm:g} mm"
                f" (99.5 % of the grains below {self.quantile_m * mm:.3g} mm{self.over})")


@dataclass(frozen=True)
class Limits:
    """What stays fixed over the frames of a movie: the crop and the two colour scales."""

    crop: Crop
    speed_max: float
    gas_max: Optional[float]


def crop_for(run: RunData, quantile_m: float, over: str = "") -> Crop:
    """The crop for a run whose grains lie below ``quantile_m`` (see the module docstring)."""
    dom = run.scene.domain
    d = run.scene.particles.diameter_m
    top = max(CROP_MIN_M, CROP_FACTOR * quantile_m + CROP_GRAINS * d)
    top = min(dom.height_y_m, math.ceil(top * 1e3) / 1e3)
    return Crop(0.0, min(dom.length_x_m, MAX_ASPECT * top), top, dom.length_x_m, dom.height_y_m, quantile_m, over)


def grain_height_quantile(frame: ParticleFrame) -> float:
    return float(np.percentile(frame.position_m[:, 1], CROP_QUANTILE)) if frame.count else 0.0


def mobile_speed_top(frame: ParticleFrame) -> float:
    """The 99th percentile of the mobile grains' speeds (the grain colour scale's top)."""
    speed = np.linalg.norm(frame.velocity_m_s, axis=1)[frame.types != FROZEN]
    return float(np.percentile(speed, 99.0)) if speed.size else 0.0


def nearest(times: Sequence[float], t: float) -> int:
    return int(np.argmin(np.abs(np.asarray(times) - t)))


class GasSpeed:
    """|U| per cell as (ny, nx), averaged over z, for the run's gas time nearest a given time."""

    def __init__(self, run: RunData):
        self.run = run
        self.mesh = block_mesh(run.scene) if run.has_gas else None
        self.times = [t for t, _ in run.gas_times]

    def index(self, t: float) -> int:
        return nearest(self.times, t)

    def speed(self, index: int) -> np.ndarray:
        m = self.mesh
        tdir = self.run.gas_times[index][1]
        u = FoamCase(tdir.parent).field(tdir, "U", m.n_cells)
        return np.linalg.norm(u, axis=1).reshape(m.nz, m.ny, m.nx).mean(axis=0)

    def max_below(self, index: int, top: float) -> float:
        rows = self.mesh.y_edges[:-1] < top
        return float(self.speed(index)[rows].max())


def limits_for(run: RunData, indices: Iterable[int]) -> Limits:
    """Limits over the snapshots ``indices``, read one at a time: the crop from the median of their
    grain-height quantiles, the colour scales from their largest values."""
    indices = list(indices)
    quantiles, speeds = [], []
    for i in indices:
        s = run.snapshots[i]
        frame = read_particles(s.particles, s.step)
        quantiles.append(grain_height_quantile(frame))
        speeds.append(mobile_speed_top(frame))
    crop = crop_for(run, float(np.median(quantiles)), ", the median over the snapshots" if len(indices) > 1 else "")
    gas_max = None
    if run.has_gas:
        gas = GasSpeed(run)
        wanted = {gas.index(run.snapshots[i].time_s) for i in indices}
        gas_max = max([SPEED_FLOOR_M_S] + [gas.max_below(j, crop.top) for j in sorted(wanted)])
    return Limits(crop, max(SPEED_FLOOR_M_S, max(speeds)), gas_max)


@dataclass(frozen=True)
class Layout:
    """Pixel boxes (left, top, width, height; from the image's top-left corner) of the picture."""

    size_px: tuple[int, int]
    axes_px: tuple[int, int, int, int]
    bars_px: tuple[tuple[int, int, int, int], ...]
    bars_horizontal: bool

    def fraction(self, box: tuple[int, int, int, int]) -> list[float]:
        """A pixel box as matplotlib's [left, bottom, width, height] figure fractions."""
        w, h = self.size_px
        left, top, bw, bh = box
        return [left / w, (h - top - bh) / h, bw / w, bh / h]


def layout_for(crop: Crop, n_bars: int) -> Layout:
    """Axes of the crop's aspect, as large as AXES_MAX_PX allows, colour bars below a wide crop
    and beside a tall one; the image size is even (video encoders need it)."""
    w_mm, h_mm = crop.width * 1e3, crop.top * 1e3
    scale = min(AXES_MAX_PX[0] / w_mm, AXES_MAX_PX[1] / h_mm)
    aw, ah = round(w_mm * scale), round(h_mm * scale)
    left, top, below = 70, 50, 45
    if aw >= ah:
        gap = 80
        bw = (aw - gap * (n_bars - 1)) // n_bars
        bars = tuple((left + k * (bw + gap), top + ah + below, bw, 16) for k in range(n_bars))
        width, height = left + aw + 40, top + ah + below + 16 + 45
    else:
        bars = tuple((left + aw + 30 + k * 110, top, 16, ah) for k in range(n_bars))
        width, height = left + aw + 30 + n_bars * 110, top + ah + below
    width = max(width, 720)
    height += CAPTION_LINE_PX * caption_lines(width) + 12  # and the margin under it
    return Layout((width + width % 2, height + height % 2), (left, top, aw, ah), bars, aw >= ah)


def caption_lines(width_px: int) -> int:
    """Lines reserved for the caption: it wraps at the image width."""
    return 3 if width_px >= 1200 else 5


def wrap_caption(parts: Sequence[str], width_px: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap("; ".join(parts), int((width_px - 16) / CAPTION_CHAR_PX)))


def scale_bar_mm(width_mm: float) -> float:
    """The largest 1-2-5 length up to a fifth of the width."""
    target = width_mm / 5.0
    base = 10.0 ** math.floor(math.log10(target))
    return max(m * base for m in (1, 2, 5) if m * base <= target)


class Picture:
    """A figure laid out for one run and one set of limits; :meth:`draw` puts a snapshot on it."""

    def __init__(self, run: RunData, limits: Limits):
        from matplotlib import colormaps
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import ListedColormap, LogNorm, Normalize
        from matplotlib.figure import Figure
        from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

        self.run, self.limits = run, limits
        crop = limits.crop
        self.gas = GasSpeed(run) if run.has_gas else None
        self.layout = layout_for(crop, 2 if self.gas else 1)
        w, h = self.layout.size_px
        self.figure = Figure(figsize=(w / DPI, h / DPI), dpi=DPI)
        FigureCanvasAgg(self.figure)
        ax = self.axes = self.figure.add_axes(self.layout.fraction(self.layout.axes_px))
        ax.set_xlim(crop.x0 * 1e3, crop.x1 * 1e3)
        ax.set_ylim(0.0, crop.top * 1e3)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        self.speed_cmap = ListedColormap(colormaps[GRAIN_CMAP](np.linspace(0.08, 0.95, 256)))
        self.speed_norm = Normalize(0.0, limits.speed_max)
        bars = [(ScalarMappable(self.speed_norm, self.speed_cmap), "max", "grain speed (m/s)")]
        self.mesh = None
        if self.gas is not None:
            base = colormaps[GAS_CMAP]
            self.gas_cmap = base.with_extremes(under=base(0.0), bad=base(0.0))
            self.gas_norm = LogNorm(limits.gas_max * 10.0 ** -GAS_DECADES, limits.gas_max)
            m = self.gas.mesh
            self.mesh = ax.pcolormesh(m.x_edges * 1e3, m.y_edges * 1e3, np.zeros((m.ny, m.nx)),
                                      cmap=self.gas_cmap, norm=self.gas_norm, shading="flat", zorder=0)
            label = "gas |U| (m/s)" + (", mean over z" if m.nz > 1 else "")
            bars.append((ScalarMappable(self.gas_norm, self.gas_cmap), "min", label))
        orientation = "horizontal" if self.layout.bars_horizontal else "vertical"
        for box, (mappable, extend, label) in zip(self.layout.bars_px, bars):
            cax = self.figure.add_axes(self.layout.fraction(box))
            self.figure.colorbar(mappable, cax=cax, orientation=orientation, extend=extend, label=label)
        self.bed_line = ax.axhline(0.0, color=BED_LINE, ls="--", lw=1.3, zorder=3)
        bar = scale_bar_mm(crop.width * 1e3)
        ax.add_artist(AnchoredSizeBar(ax.transData, bar, f"{bar:g} mm", loc="upper right", pad=0.4,
                                      borderpad=0.6, sep=4, size_vertical=crop.top * 1e3 / 150, zorder=4))
        self.title = self.figure.text(0.5, 1.0 - 18 / h, "", ha="center", va="center", fontsize=12)
        self.caption = self.figure.text(8 / w, 6 / h, "", ha="left", va="bottom", fontsize=9)
        self._grains: list = []

    def draw(self, index: int) -> None:
        """Draw snapshot ``index`` of the run (replacing the one drawn before)."""
        from matplotlib.collections import EllipseCollection

        run, crop = self.run, self.limits.crop
        snap = run.snapshots[index]
        frame = read_particles(snap.particles, snap.step)
        order = np.argsort(frame.position_m[:, 2], kind="stable")  # a slab seen from +z: nearest last
        xy = frame.position_m[order, :2] * 1e3
        size = 2e3 * frame.radius_m[order]
        speed = np.linalg.norm(frame.velocity_m_s[order], axis=1)
        frozen = frame.types[order] == FROZEN
        for artist in self._grains:
            artist.remove()
        self._grains = []
        for sel, colour in ((frozen, FROZEN_GREY), (~frozen, None)):
            coll = EllipseCollection(size[sel], size[sel], 0.0, units="xy", offsets=xy[sel],
                                     offset_transform=self.axes.transData, linewidths=0, zorder=1 + (colour is None))
            if colour is None:
                coll.set_array(speed[sel])
                coll.set_cmap(self.speed_cmap)
                coll.set_norm(self.speed_norm)
            else:
                coll.set_facecolor(colour)
            self.axes.add_collection(coll, autolim=False)
            self._grains.append(coll)
        surface = measure_bed(run.scene, frame).surface_height_m
        self.bed_line.set_ydata([surface * 1e3] * 2)
        if self.gas is not None:
            j = self.gas.index(snap.time_s)
            self.mesh.set_array(self.gas.speed(j).ravel())
            gas_text = f"gas |U| at t = {self.gas.times[j]:.4g} s"
        else:
            gas_text = "no gas (a dry run)"
        above = int(np.count_nonzero(frame.position_m[:, 1] > crop.top))
        side = "; side view of the slab, all z" if run.scene.domain.dimension == "3d" else ""
        self.title.set_text(f"{run.scene.name}: t = {snap.time_s:.4g} s (snapshot {index + 1} of {len(run.snapshots)})")
        parts = [f"{crop.caption()}", f"{above} of {frame.count} grains above it{side}",
                 f"bed surface y = {surface * 1e3:.3g} mm (dashed)", "frozen bed grains grey", gas_text]
        self.caption.set_text(wrap_caption(parts, self.layout.size_px[0]))

    def png_bytes(self) -> bytes:
        from io import BytesIO

        buf = BytesIO()
        self.figure.savefig(buf, format="png", dpi=DPI)
        return buf.getvalue()

    def rgb(self) -> np.ndarray:
        """The drawn figure as an (height, width, 3) uint8 array."""
        canvas = self.figure.canvas
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def write_picture(run: RunData, index: int, out) -> Picture:
    """Write snapshot ``index`` as a PNG (atomically); returns the picture drawn."""
    from ..rundir.layout import write_atomic

    picture = Picture(run, limits_for(run, [index]))
    picture.draw(index)
    write_atomic(out, picture.png_bytes())
    return picture
