"""An RGB frame of a tank, a fish's trajectory and its targets, drawn with numpy (no display).

What ``render()`` of the environments returns (``render_mode="rgb_array"``): a uint8 array
(H, W, 3), the tank seen from above (X to the right, Y up), :data:`PIXELS_PER_M` px per metre
of the 2 m tanks (capped for larger ones so the frame stays at most :data:`MAX_WIDTH_PX` wide).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["frame", "PIXELS_PER_M", "MAX_WIDTH_PX"]

PIXELS_PER_M = 300
MAX_WIDTH_PX = 640
_MARGIN = 10
_WATER = (235, 244, 250)
_WALL = (60, 60, 60)
_TRACK = (31, 119, 180)
_FISH = (214, 39, 40)
_DONE = (44, 160, 44)
_TODO = (255, 127, 14)
_CURRENT = (148, 103, 189)


class _Canvas:
    def __init__(self, length: float, width: float):
        self.scale = min(PIXELS_PER_M, (MAX_WIDTH_PX - 2 * _MARGIN) / length)
        self.w = round(length * self.scale) + 2 * _MARGIN
        self.h = round(width * self.scale) + 2 * _MARGIN
        self.img = np.empty((self.h, self.w, 3), dtype=np.uint8)
        self.img[:] = _WATER

    def px(self, xy) -> np.ndarray:
        """World points (m, 2) [m] -> pixel (col, row) floats."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.stack([_MARGIN + xy[:, 0] * self.scale,
                         self.h - 1 - _MARGIN - xy[:, 1] * self.scale], axis=1)

    def dots(self, p: np.ndarray, color, r: int = 1) -> None:
        p = np.round(p[np.isfinite(p).all(axis=1)]).astype(np.int64)
        for dx in range(-r + 1, r):
            for dy in range(-r + 1, r):
                c, rr = p[:, 0] + dx, p[:, 1] + dy
                ok = (c >= 0) & (c < self.w) & (rr >= 0) & (rr < self.h)
                self.img[rr[ok], c[ok]] = color

    def polyline(self, xy, color, r: int = 1) -> None:
        p = self.px(xy)
        if len(p) == 1:
            self.dots(p, color, r)
            return
        seg = np.diff(p, axis=0)
        n = np.maximum(np.ceil(np.abs(seg).max(axis=1)), 1).astype(np.int64)
        pts = [p[:-1][i] + seg[i] * (np.arange(n[i] + 1)[:, None] / n[i]) for i in range(len(seg))
               if np.isfinite(seg[i]).all()]
        if pts:
            self.dots(np.concatenate(pts), color, r)

    def circle(self, centre, radius_m: float, color, r: int = 1) -> None:
        a = np.linspace(0, 2 * math.pi, 64)
        c = np.asarray(centre, dtype=float)
        self.polyline(np.stack([c[0] + radius_m * np.cos(a), c[1] + radius_m * np.sin(a)], 1),
                      color, r)


def frame(tank_length: float, tank_width: float, track: np.ndarray, pose: np.ndarray, *,
          waypoints: np.ndarray | None = None, reached: int = 0, reach_radius: float = 0.05,
          station: np.ndarray | None = None, target_heading: float | None = None,
          current: tuple[float, float] = (0.0, 0.0), body_length: float = 0.15) -> np.ndarray:
    """The frame (H, W, 3) uint8: walls, the track (m, 2) [m], the fish at ``pose`` (X, Y [m],
    psi [rad]) as an arrow one body length long, waypoints (k, 2) (the first ``reached`` in
    green, the others orange, with their reach circles), a station (cross and 5 cm circle), a
    target heading [rad] (a purple line from the fish) and the current (an arrow in a corner)."""
    cv = _Canvas(tank_length, tank_width)
    corners = np.array([[0, 0], [tank_length, 0], [tank_length, tank_width], [0, tank_width],
                        [0, 0]], dtype=float)
    cv.polyline(corners, _WALL, 2)
    if waypoints is not None:
        for k, w in enumerate(np.asarray(waypoints, dtype=float)):
            cv.circle(w, reach_radius, _DONE if k < reached else _TODO, 2)
    if station is not None:
        s = np.asarray(station, dtype=float)
        for d in ((0.03, 0), (0, 0.03)):
            cv.polyline(np.array([s - d, s + d]), _TODO, 2)
        cv.circle(s, 0.05, _TODO, 1)
    if len(track):
        cv.polyline(np.asarray(track, dtype=float), _TRACK, 1)
    x, y, psi = (float(v) for v in pose)
    if math.isfinite(x) and math.isfinite(y) and math.isfinite(psi):
        head = np.array([x, y]) + 0.5 * body_length * np.array([math.cos(psi), math.sin(psi)])
        tail = np.array([x, y]) - 0.5 * body_length * np.array([math.cos(psi), math.sin(psi)])
        cv.polyline(np.array([tail, head]), _FISH, 2)
        for side in (1, -1):
            barb = head - 0.3 * body_length * np.array([math.cos(psi + side * 0.5),
                                                        math.sin(psi + side * 0.5)])
            cv.polyline(np.array([head, barb]), _FISH, 2)
        if target_heading is not None:
            tip = np.array([x, y]) + body_length * np.array([math.cos(target_heading),
                                                             math.sin(target_heading)])
            cv.polyline(np.array([[x, y], tip]), _CURRENT, 1)
    if any(current):
        u = np.asarray(current, dtype=float) / math.hypot(*current) * 0.1
        base = np.array([0.15, tank_width - 0.08]) if u[0] >= 0 else \
            np.array([tank_length - 0.15, tank_width - 0.08])
        cv.polyline(np.array([base, base + u]), _CURRENT, 2)
        cv.dots(cv.px(base + u), _CURRENT, 3)
    return cv.img
