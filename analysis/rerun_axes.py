"""A plot with axes inside a Rerun ``Spatial2DView`` (the viewer has no XY plot).

Rerun 0.41's ``TimeSeriesView`` plots scalars against the global timeline only: its y
axis cannot point down (a reversed ``ScalarAxis`` range is put back in order), has no
log scale, and durations are labelled "+1m"; its ``BarChartView`` has neither units nor
a log axis. The paper's figures need depth pointing down, dive seconds, log amplitudes
and phase portraits (z̃ against ż̃). So the report draws those figures as 2D geometry:
a frame, grid, tick labels and titles (``Points2D`` labels) around the data
(``LineStrips2D``) in frame units, the framing set by ``VisualBounds2D``.

Frame units: the frame is ``width`` × 1 with its origin top left and +y down (the 2D
view's convention); :meth:`Axes.xy` maps data to it (log, and depth-down when
``y_down``). The frame is sized from the view's expected pixel size so that the labels,
which the viewer draws at a fixed pixel size, have room. Ticks come from matplotlib's
locators, so both renderers place them alike.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun as rr
from matplotlib.ticker import LogLocator, MaxNLocator

CHAR_PX = 7.4  # width of one label character in the viewer (13 px font)
ROW_PX = 20.0  # height of one label row
TICK_RGBA = (200, 200, 200, 255)
FRAME_RGBA = (150, 150, 150, 255)
GRID_RGBA = (80, 80, 80, 255)
TEXT_RGBA = (235, 235, 235, 255)
SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")

Entity = tuple[str, object]  # (path relative to the panel's origin, archetype)


def tick_label(v: float, step: float) -> str:
    """A tick value with as many decimals as the tick step needs ("−" as the minus)."""
    if v == 0:
        return "0"
    dec = max(0, -math.floor(math.log10(step) + 1e-9)) if step > 0 else 2
    return f"{v:.{dec}f}".replace("-", "−")


def log_tick_label(v: float) -> str:
    """10ⁿ for a decade tick, k·10ⁿ between decades."""
    e = math.floor(math.log10(v) + 1e-9)
    k = v / 10**e
    power = "10" + str(e).translate(SUPERSCRIPT)
    return power if abs(k - 1) < 1e-6 else f"{k:g}·{power}"


@dataclass(frozen=True)
class Axes:
    """Data limits, labels and the frame's size in a view of ``view_px`` pixels."""

    x_lim: tuple[float, float]
    y_lim: tuple[float, float]
    x_label: str
    y_label: str
    title: str
    view_px: tuple[float, float] = (800.0, 450.0)
    x_log: bool = False
    y_log: bool = False
    y_down: bool = False  # larger y further down (depth)
    legend_rows: int = 1
    left_chars: int = 7  # widest y tick label, in characters
    x_ticks: Sequence[tuple[float, str]] | None = field(default=None)  # fixed (value, label)

    # --- geometry (frame units: height 1)
    @property
    def margins_px(self) -> tuple[float, float, float, float]:
        """left, right, top, bottom margins in pixels."""
        return (self.left_chars * CHAR_PX + 18.0, 16.0,
                ROW_PX * (2 + self.legend_rows) + 6.0, ROW_PX * 2 + 8.0)

    @property
    def px(self) -> float:
        """Pixels per frame unit (the frame is 1 unit high)."""
        _, _, top, bottom = self.margins_px
        return max(self.view_px[1] - top - bottom, 40.0)

    @property
    def width(self) -> float:
        """Frame width in frame units."""
        left, right = self.margins_px[0], self.margins_px[1]
        return max(self.view_px[0] - left - right, 60.0) / self.px

    def _norm(self, v: np.ndarray, lim: tuple[float, float], log: bool) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        lo, hi = lim
        if log:
            v, lo, hi = np.log10(np.maximum(v, lo)), math.log10(lo), math.log10(hi)
        return np.clip((v - lo) / (hi - lo), 0.0, 1.0)

    def fx(self, x: np.ndarray | float) -> np.ndarray:
        """Frame x of data x (clipped to the frame)."""
        return self._norm(x, self.x_lim, self.x_log) * self.width

    def fy(self, y: np.ndarray | float) -> np.ndarray:
        """Frame y of data y (clipped; up unless ``y_down``)."""
        n = self._norm(y, self.y_lim, self.y_log)
        return n if self.y_down else 1.0 - n

    def xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N, 2) frame points of data points."""
        return np.column_stack([self.fx(x), self.fy(y)])

    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """x_range, y_range of the view's ``VisualBounds2D``: frame plus margins."""
        left, right, top, bottom = (m / self.px for m in self.margins_px)
        return (-left, self.width + right), (-top, 1.0 + bottom)

    # --- ticks
    def _ticks(self, lim: tuple[float, float], log: bool, n: int) -> list[tuple[float, str]]:
        lo, hi = lim
        if log:
            few = math.log10(hi / lo) < 2.5  # a decade or two: ticks at 1, 2, 5 of each
            loc = LogLocator(base=10, subs=(1.0, 2.0, 5.0) if few else (1.0,))
            vals = [float(v) for v in loc.tick_values(lo, hi) if lo * 0.9999 <= v <= hi * 1.0001]
            return [(v, log_tick_label(v)) for v in vals]
        vals = MaxNLocator(nbins=max(2, n), steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
        step = float(vals[1] - vals[0]) if len(vals) > 1 else abs(hi - lo)
        eps = 1e-9 * abs(hi - lo)
        return [(float(v), tick_label(float(v), step)) for v in vals
                if lo - eps <= v <= hi + eps]

    def x_tick_list(self) -> list[tuple[float, str]]:
        """(value, label) of the x ticks."""
        if self.x_ticks is not None:
            return list(self.x_ticks)
        return self._ticks(self.x_lim, self.x_log, int(self.width * self.px / 90))

    def y_tick_list(self) -> list[tuple[float, str]]:
        """(value, label) of the y ticks."""
        return self._ticks(self.y_lim, self.y_log, int(self.px / 55))

    # --- entities
    def text(self, x_frame: float, y_frame: float, label: str,
             rgba: Sequence[int] = TEXT_RGBA) -> rr.Points2D:
        """A label whose box is centred on ``x_frame`` with its top at ``y_frame``."""
        return rr.Points2D([[x_frame, y_frame]], radii=[0.0], labels=[label],
                           show_labels=True, colors=[rgba], draw_order=50.0)

    def frame_entities(self) -> list[Entity]:
        """Frame, grid, tick labels, axis labels and title."""
        w, u = self.width, 1.0 / self.px
        xt, yt = self.x_tick_list(), self.y_tick_list()
        grid = [[[self.fx(v), 0.0], [self.fx(v), 1.0]] for v, _ in xt]
        grid += [[[0.0, self.fy(v)], [w, self.fy(v)]] for v, _ in yt]
        out: list[Entity] = [
            ("axes/frame", rr.LineStrips2D([[[0, 0], [w, 0], [w, 1], [0, 1], [0, 0]]],
                                           colors=[FRAME_RGBA], radii=[-0.75],
                                           draw_order=3.0)),
        ]
        if grid:
            out.append(("axes/grid", rr.LineStrips2D(grid, colors=[GRID_RGBA], radii=[-0.5],
                                                     draw_order=0.5)))
        if xt:
            out.append(("axes/x_ticks", rr.Points2D(
                [[float(self.fx(v)), 1.0 + 4 * u] for v, _ in xt], radii=[0.0],
                labels=[t for _, t in xt], show_labels=True, colors=[TICK_RGBA],
                draw_order=50.0)))
        if yt:
            pos = [[-(len(t) * CHAR_PX / 2 + 10) * u, float(self.fy(v)) - ROW_PX / 2 * u]
                   for v, t in yt]
            out.append(("axes/y_ticks", rr.Points2D(pos, radii=[0.0], labels=[t for _, t in yt],
                                                    show_labels=True, colors=[TICK_RGBA],
                                                    draw_order=50.0)))
        out.append(("axes/x_label", self.text(w / 2, 1.0 + (ROW_PX + 6) * u, self.x_label)))
        y_lab_x = -self.margins_px[0] * u + len(self.y_label) * CHAR_PX / 2 * u
        out.append(("axes/y_label", self.text(y_lab_x, -(ROW_PX * (1 + self.legend_rows) + 4) * u,
                                              self.y_label, TICK_RGBA)))
        out.append(("axes/title", self.text(w / 2, -self.margins_px[2] * u, self.title)))
        return out

    def legend(self, entries: Sequence[tuple[str, Sequence[int]]]) -> list[Entity]:
        """Coloured labels in rows above the frame, right-aligned, wrapping as needed."""
        u = 1.0 / self.px
        rows: list[list[tuple[str, Sequence[int]]]] = [[]]
        room = self.width * self.px * 0.95
        used = 0.0
        for text, rgba in entries:
            wpx = len(text) * CHAR_PX + 14
            if rows[-1] and used + wpx > room:
                if len(rows) == self.legend_rows:  # no room left: say so, drop the rest
                    rows[-1].append(("…", TICK_RGBA))
                    break
                rows.append([])
                used = 0.0
            rows[-1].append((text, rgba))
            used += wpx
        pos, labels, colors = [], [], []
        for i, row in enumerate(rows):
            x = self.width * self.px
            y = -(ROW_PX * (len(rows) - i) + 2) * u
            for text, rgba in reversed(row):
                wpx = len(text) * CHAR_PX + 14
                pos.append([(x - wpx / 2) * u, y])
                labels.append(text)
                colors.append(rgba)
                x -= wpx
        if not pos:
            return []
        return [("legend", rr.Points2D(pos, radii=[0.0], labels=labels, show_labels=True,
                                       colors=colors, draw_order=50.0))]

    # --- data
    def line(self, x: np.ndarray, y: np.ndarray, rgba: Sequence[int], width_px: float = 1.5,
             label: str | None = None, order: float = 10.0) -> rr.LineStrips2D:
        """One data curve (clipped to the frame)."""
        return rr.LineStrips2D([self.xy(x, y)], colors=[rgba], radii=[-width_px / 2],
                               labels=[label] if label else None, show_labels=False,
                               draw_order=order)

    def band(self, x: np.ndarray, low: np.ndarray, high: np.ndarray,
             rgba: Sequence[int]) -> rr.LineStrips2D:
        """A filled band between two curves, as touching vertical strokes."""
        fx = self.fx(x)
        lo, hi = self.fy(low), self.fy(high)
        segs = np.stack([np.column_stack([fx, lo]), np.column_stack([fx, hi])], axis=1)
        half = 0.6 * float(np.median(np.diff(fx))) if fx.size > 1 else 0.002
        return rr.LineStrips2D(segs, colors=[rgba], radii=[max(half, 1e-5)], draw_order=5.0)

    def fill(self, x0: float, x1: float, rgba: Sequence[int]) -> rr.LineStrips2D:
        """A filled full-height strip between data x0 and x1 (touching thin strokes)."""
        a, b = float(self.fx(x0)), float(self.fx(x1))
        k = max(2, int((b - a) * self.px / 2.0))
        xs = np.linspace(a, b, k)
        segs = np.stack([np.column_stack([xs, np.zeros(k)]), np.column_stack([xs, np.ones(k)])],
                        axis=1)
        return rr.LineStrips2D(segs, colors=[rgba], radii=[-1.2], draw_order=1.0)

    def hline(self, y: float, rgba: Sequence[int], width_px: float = 1.0) -> rr.LineStrips2D:
        """A horizontal line across the frame at data y."""
        fy = float(self.fy(y))
        return rr.LineStrips2D([[[0.0, fy], [self.width, fy]]], colors=[rgba],
                               radii=[-width_px / 2], draw_order=4.0)

    def vline(self, x: float, rgba: Sequence[int], width_px: float = 1.0) -> rr.LineStrips2D:
        """A vertical line across the frame at data x."""
        fx = float(self.fx(x))
        return rr.LineStrips2D([[[fx, 0.0], [fx, 1.0]]], colors=[rgba], radii=[-width_px / 2],
                               draw_order=4.0)

    def box(self, x0: float, x1: float, y0: float, y1: float, rgba: Sequence[int],
            label: str | None = None, width_px: float = 1.2) -> rr.LineStrips2D:
        """An unfilled rectangle between data corners."""
        a, b = float(self.fx(x0)), float(self.fx(x1))
        c, d = float(self.fy(y0)), float(self.fy(y1))
        return rr.LineStrips2D([[[a, c], [b, c], [b, d], [a, d], [a, c]]], colors=[rgba],
                               radii=[-width_px / 2], labels=[label] if label else None,
                               show_labels=False, draw_order=8.0)

    def points(self, x: Sequence[float], y: Sequence[float], rgba: Sequence[int],
               size_px: float = 4.0, labels: Sequence[str] | None = None,
               order: float = 20.0) -> rr.Points2D:
        """Markers at data points, optionally labelled (label below the marker)."""
        return rr.Points2D(self.xy(np.asarray(x, float), np.asarray(y, float)), colors=[rgba],
                           radii=[-size_px / 2], labels=list(labels) if labels else None,
                           show_labels=bool(labels), draw_order=order)


def padded(lo: float, hi: float, frac: float = 0.06, min_span: float = 1e-9
           ) -> tuple[float, float]:
    """``(lo, hi)`` widened by ``frac`` of the span on both sides (never empty)."""
    span = max(hi - lo, min_span)
    return lo - frac * span, hi + frac * span


def symmetric(extent: float, frac: float = 0.08) -> tuple[float, float]:
    """``(−a, a)`` around zero holding ``extent``."""
    a = max(abs(extent), 1e-12) * (1 + frac)
    return -a, a
