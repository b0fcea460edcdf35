"""The frames of a 3-D animation of the fins over one fin-beat cycle (issue 10), in the body frame.

Everything drawn is computed here from the model's own kinematics, from a run's time series;
:mod:`labriform.plots` only draws the arrays (:func:`write_animation` hands them over).

Geometry (body frame, m; DESIGN §2): the left fin's servo base is at ``c_p j``. At servo angle
gamma (:func:`labriform.kinematics.servo_angle`, the gait's schedule at the frame's time) and
feathering angle Lambda (the run's ``Lambda_left``), the rigid fin's frame ``(m, n, p)`` is that
of eqs 8-10 (:func:`labriform.kinematics.fin_frame`); the servo arm runs from the base to
``l1 m``, and the rigid fin's point at span ``s`` and chord depth ``c`` is
``r = (l1 + s) m + c p`` (fig 5, :func:`labriform.kinematics.point_position`), for ``c`` in
``[0, c(s)]`` with the planform's chord (:func:`labriform.planform.chord`).

A segmented fin (DESIGN §7 item 4; the run's ``theta_left`` with dims ``("time", "segment")``)
bends the span out of the fin's plane with the chain conventions shared by every
implementation: ``Theta_k = theta_1 + ... + theta_k``, segment k's span direction
``m_k = cos(Theta_k) m + sin(Theta_k) n``, ``p`` unchanged, ``ds = S / N``, hinge k at
``r_k = l1 m + sum_{j<k} ds m_j``, and the point at local span ``u`` in ``[0, ds]`` and chord
depth ``c`` is ``r_k + u m_k + c p``. ``N = 0`` (or no ``theta`` variable) is the rigid fin.

The right fin is the mirror image of the left in the body's x-z plane (DESIGN §2): its points
are those of a left fin at the right fin's own (gamma, Lambda, theta), with y -> -y.

State between samples: the series holds the states at its sample times (the reference path's
dense output). A frame at a sample time takes the sample exactly; between samples the angles
are interpolated linearly, never across a stroke change (where the reset stopper sets Lambda
to 0: a jump), so a frame at or just after a reset shows the held fin (the state just after
the jump), not a blend; near a stroke's ends the two nearest samples inside the stroke
extrapolate. The error is O(h^2) in the sample spacing h; :func:`anchored_frames` samples the
run at 32 points per frame interval: measured against a run sampled at the frame times,
4e-7 rad for JF1 at 2 Hz with P/R = 1.3 and 1e-6 rad for JF2 at 4 Hz (with P/R = 1 the
frames fall on samples; ``tests/analysis/test_animation.py`` holds it below 1e-5 rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import experiments as ex
from .kinematics import (
    fin_frame,
    in_power_stroke,
    point_position,
    servo_angle,
    stroke_boundaries,
)
from .params import Fish, Gait, ModelOptions, ParameterError
from .planform import chord, pieces

__all__ = ["FinFrames", "Frames", "fin_frames", "anchored_frames", "write_animation",
           "chain_points", "DEFAULT_FRAMES", "MAX_FRAMES", "SAMPLES_PER_FRAME"]

#: frames per cycle by default, and the most one animation may have
DEFAULT_FRAMES, MAX_FRAMES = 24, 1000
#: output samples of the run per frame interval (sets the interpolation error, see above)
SAMPLES_PER_FRAME = 32
#: span intervals of the drawn outline (the hinges and a table's points are added to them)
N_DRAW = 32
SIDES = ("left", "right")


@dataclass(frozen=True)
class FinFrames:
    """One fin over the frames (body frame, SI).

    side : "left" or "right"; base : (3,) servo base [m]
    gamma, Lambda : (n,) servo and feathering angles [rad]; theta : (n, N) bending angles [rad]
    stroke : (n,) "power", "recovery" or "rest"
    s : (P,) span stations of the outline [m]; chord : (P,) c(s) there [m]
    arm : (n, 2, 3) servo base and arm end [m]
    span : (n, P, 3) the span (feathering) axis, c = 0 [m]; edge : (n, P, 3) the free edge,
    c = c(s) [m]; outline : (n, 2P + 1, 3) the closed fin outline (root along the axis to the
    tip, back along the free edge, closed at the root) [m]
    hinges : (n, N + 1, 3) the hinges r_1..r_N and the tip on the axis (rigid: root, tip) [m]
    tip : (n, 3) the tip on the span axis (s = S, c = 0) [m]; corner : (n, 3) the free edge's
    tip (s = S, c = c(S)) [m]
    bend : (n,) the tip's bending deflection along the fin normal n, from where the rigid fin's
    tip ``(l1 + S) m`` would be [m] (0 for the rigid fin)
    """

    side: str
    base: np.ndarray
    gamma: np.ndarray
    Lambda: np.ndarray
    theta: np.ndarray
    stroke: tuple
    s: np.ndarray
    chord: np.ndarray
    arm: np.ndarray
    span: np.ndarray
    edge: np.ndarray
    outline: np.ndarray
    hinges: np.ndarray
    tip: np.ndarray
    corner: np.ndarray
    bend: np.ndarray


@dataclass(frozen=True)
class Frames:
    """The frames of one fin-beat cycle: times, the fins' geometry and the fixed view.

    times : (n,) frame times [s], ``t_start + k period / n``; period : the fin-beat period T0 [s]
    fins : the drawn fins (left first); n_segments : N (0: rigid)
    limits : ((x0, x1), (y0, y1), (z0, z1)) [m], fixed for every frame, holding every point
    title : what was run (joint, gait, options), for the figure
    """

    times: np.ndarray
    t_start: float
    period: float
    fins: tuple
    n_segments: int
    limits: tuple
    title: str = ""

    @property
    def n_frames(self) -> int:
        return int(self.times.size)

    def fin(self, side: str) -> FinFrames:
        for f in self.fins:
            if f.side == side:
                return f
        raise KeyError(f"no {side} fin in these frames (drawn: "
                       f"{', '.join(f.side for f in self.fins)})")


def chain_points(s, c, gamma, Lam, theta, l1: float, S: float) -> np.ndarray:
    """Points of a left fin relative to its servo base [m], shape ``(n, P, 3)``.

    ``s, c`` : (P,) span position [m] and chord depth [m] of each point; ``gamma, Lam`` : (n,)
    [rad]; ``theta`` : (n, N) bending angles [rad] (N = 0: the rigid fin, eqs 8-10 and fig 5
    through :func:`labriform.kinematics.point_position`); ``l1, S`` [m]. The chain conventions
    are in the module docstring.
    """
    s = np.asarray(s, dtype=float)
    c = np.asarray(c, dtype=float)
    gamma = np.asarray(gamma, dtype=float)
    Lam = np.asarray(Lam, dtype=float)
    theta = np.asarray(theta, dtype=float).reshape(gamma.size, -1)
    N = theta.shape[1]
    out = np.empty((gamma.size, s.size, 3))
    for i in range(gamma.size):
        cg, sg = math.cos(gamma[i]), math.sin(gamma[i])
        cL, sL = math.cos(Lam[i]), math.sin(Lam[i])
        if N == 0:
            x, y, z = point_position(l1 + s, c, cg, sg, cL, sL)
            out[i] = np.stack([x, y, z], axis=-1)
            continue
        mx, my, nx, ny, nz, px, py, pz = fin_frame(cg, sg, cL, sL)   # eqs 8-10
        m, n, p = np.array([mx, my, 0.0]), np.array([nx, ny, nz]), np.array([px, py, pz])
        Th = np.cumsum(theta[i])
        mk = np.cos(Th)[:, None] * m + np.sin(Th)[:, None] * n     # (N, 3) segment spans
        ds = S / N
        hinge = l1 * m + np.concatenate([np.zeros((1, 3)), np.cumsum(ds * mk, axis=0)[:-1]])
        k = np.minimum((s / ds).astype(int), N - 1)                 # segment of each point
        u = s - k * ds
        out[i] = hinge[k] + u[:, None] * mk[k] + c[:, None] * p
    return out


def _stations(fin, N: int) -> np.ndarray:
    """The outline's span stations [m]: a uniform grid, every hinge and every planform kink."""
    S = fin.S
    s = [np.linspace(0.0, S, N_DRAW + 1)]
    if N:
        s.append(np.arange(N + 1) * (S / N))
    s.append(np.array([b for _, b in pieces(fin)]))
    s = np.unique(np.clip(np.concatenate(s), 0.0, S))
    return s


def _at(t, v, times, breaks) -> np.ndarray:
    """``v`` (samples at ``t``; shape (T,) or (T, K)) at ``times``: linear within each piece
    between consecutive ``breaks`` (right-continuous: a sample at a break opens the next
    piece), extrapolated from the piece's two nearest samples at its ends; exact at samples."""
    v = np.asarray(v, dtype=float)
    flat = v.reshape(t.size, -1)
    edges = np.concatenate([[-np.inf], np.asarray(sorted(breaks), dtype=float), [np.inf]])
    piece_t = np.searchsorted(edges, t, side="right")
    piece_f = np.searchsorted(edges, times, side="right")
    out = np.empty((times.size, flat.shape[1]))
    for j, tf in enumerate(times):
        sel = np.flatnonzero(piece_t == piece_f[j])
        if sel.size == 0:
            raise ValueError(f"the series has no sample in the stroke around t = {tf:.6g} s: "
                             "sample it more densely")
        ts = t[sel]
        if sel.size == 1:
            out[j] = flat[sel[0]]
            continue
        k = int(np.searchsorted(ts, tf, side="right")) - 1
        if 0 <= k < ts.size and ts[k] == tf:
            out[j] = flat[sel[k]]                                    # a sample: exact
            continue
        k = min(max(k, 0), ts.size - 2)
        a, b = sel[k], sel[k + 1]
        w = (tf - t[a]) / (t[b] - t[a])
        out[j] = flat[a] + w * (flat[b] - flat[a])
    return out.reshape((times.size,) + v.shape[1:])


def _gaits_of(result_or_series, gaits):
    if gaits is not None:
        return tuple(gaits)
    model = getattr(result_or_series, "model", None)
    if model is not None:
        return tuple(model.gaits)
    attrs = _series_of(result_or_series).attrs
    try:
        g = Gait.from_deg(float(attrs["freq_hz"]), float(attrs["amplitude_deg"]),
                          float(attrs["pr"]))
    except KeyError as e:
        raise ParameterError(f"series attribute {e.args[0]!r} is missing: give gaits= (the "
                             "fins' gaits) or a series with freq_hz, amplitude_deg, pr") from None
    return (g, g)


def _series_of(result_or_series):
    series = getattr(result_or_series, "series", result_or_series)
    if series is None:
        raise ParameterError("the result has no time series: run it with keep_series=True")
    if "time" not in getattr(series, "coords", {}):
        raise ParameterError(f"{type(series).__name__} is not a time series: expected an "
                             "experiment result or its series Dataset (a 'time' coordinate)")
    return series


def _check_n_frames(n_frames) -> int:
    if isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer)) \
            or not 2 <= int(n_frames) <= MAX_FRAMES:
        raise ParameterError(f"n_frames = {n_frames!r} is invalid: must be an integer from 2 "
                             f"to {MAX_FRAMES}")
    return int(n_frames)


def fin_frames(result_or_series, fish: Fish, options: ModelOptions | None = None,
               n_frames: int = DEFAULT_FRAMES, *, fins: str = "both", gaits=None,
               title: str = "") -> Frames:
    """The frames of the last whole fin-beat cycle of a run, in the body frame.

    Parameters
    ----------
    result_or_series : an experiment result (its ``series`` and ``model.gaits``) or a series
        Dataset with ``time`` [s], ``Lambda_left``/``Lambda_right`` [rad], optionally
        ``theta_left``/``theta_right`` [rad] (dims ``time, segment``) and, without ``gaits``,
        the attributes ``freq_hz``, ``amplitude_deg``, ``pr`` (both fins on that gait).
    fish : the fish that ran (fin geometry, servo bases).
    options : the model options that ran (``fin_segments`` must match the series' segments).
    n_frames : frames per cycle, 2 to :data:`MAX_FRAMES`.
    fins : ``"left"`` or ``"both"``.
    gaits : ``(left, right)`` gaits (None: a fin resting at 90 deg), overriding the result's.

    Returns
    -------
    Frames
        Frame k at ``t_start + k T0 / n``, where ``t_start`` is the last power-stroke start
        (of the first beating fin) whose cycle ends within the series (a series shorter than
        that: the cycle that ends at its last sample). A frame at a stroke
        change shows the state just after it (a reset: the fin on its stopper).
    """
    n = _check_n_frames(n_frames)
    if fins not in ("left", "both"):
        raise ParameterError(f"fins = {fins!r} is invalid: valid choices are left, both")
    options = options or ModelOptions()
    series = _series_of(result_or_series)
    gaits = _gaits_of(result_or_series, gaits)
    beating = [g for g in gaits if g is not None]
    if not beating:
        raise ParameterError("gaits = (None, None) is invalid: no fin beats, so there is no cycle "
                             "to animate")
    g0 = beating[0]
    T0 = g0.period
    t = np.asarray(series["time"].values, dtype=float)
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ParameterError("the series' time must hold at least two increasing samples")
    # the last whole cycle from a power-stroke start (t = k T0 - T_p / 2) inside the series,
    # else the cycle that ends at the series' last sample
    tol = 1e-12 * max(1.0, abs(t[0]))
    k = math.floor((t[-1] + 0.5 * g0.T_p) / T0 + 1e-9) - 1
    t_start = k * T0 - 0.5 * g0.T_p
    if t_start < t[0] - tol:
        t_start = float(t[-1]) - T0
    if t_start < t[0] - tol:
        raise ParameterError(f"the series spans [{t[0]:.6g}, {t[-1]:.6g}] s: shorter than one "
                             f"fin-beat cycle (T0 = {T0:.6g} s)")
    times = t_start + np.arange(n) * (T0 / n)
    N = int(options.fin_segments)
    fin, body = fish.fin, fish.body
    s = _stations(fin, N)
    c_edge = np.asarray(chord(fin, s), dtype=float) * np.ones_like(s)
    out = []
    for side_i, side in enumerate(SIDES[:1] if fins == "left" else SIDES):
        gait = gaits[side_i]
        lam = _variable(series, f"Lambda_{side}")
        breaks = [tb for tb, _ in stroke_boundaries(gait, float(t[0]) - 1.0, float(t[-1]))]
        Lam = _at(t, lam, times, breaks)
        theta = _theta(series, side, N, t, times, breaks)
        gam = np.array([servo_angle(float(tf), gait)[0] for tf in times])
        stroke = tuple("rest" if gait is None else
                       "power" if in_power_stroke(float(tf), gait) else "recovery"
                       for tf in times)
        axis = chain_points(s, np.zeros_like(s), gam, Lam, theta, fin.l1, fin.S)
        edge = chain_points(s, c_edge, gam, Lam, theta, fin.l1, fin.S)
        sh = (np.arange(N + 1) * (fin.S / N)) if N else np.array([0.0, fin.S])
        hinges = chain_points(sh, np.zeros_like(sh), gam, Lam, theta, fin.l1, fin.S)
        arm = chain_points(np.array([-fin.l1, 0.0]), np.zeros(2), gam, Lam,
                           np.zeros((n, 0)), fin.l1, fin.S)   # base and arm end, on m
        bend = _bend(axis[:, -1], gam, Lam, fin.l1 + fin.S)
        base = np.array([0.0, body.c_p, 0.0])
        pts = [arm, axis, edge, hinges]
        if side == "right":                                          # mirror: y -> -y
            pts = [q * np.array([1.0, -1.0, 1.0]) for q in pts]
            base = base * np.array([1.0, -1.0, 1.0])
        arm, axis, edge, hinges = (q + base for q in pts)
        outline = np.concatenate([axis, edge[:, ::-1], axis[:, :1]], axis=1)
        out.append(FinFrames(side=side, base=base, gamma=gam, Lambda=Lam, theta=theta,
                             stroke=stroke, s=s, chord=c_edge, arm=arm, span=axis, edge=edge,
                             outline=outline, hinges=hinges, tip=axis[:, -1].copy(),
                             corner=edge[:, -1].copy(), bend=bend))
    return Frames(times=times, t_start=float(t_start), period=float(T0), fins=tuple(out),
                  n_segments=N, limits=_limits(out), title=title)


def _bend(tip, gamma, Lam, R: float) -> np.ndarray:
    """``(tip - R m) . n`` [m] per frame (left-fin coordinates, before the mirror)."""
    out = np.empty(gamma.size)
    for i in range(gamma.size):
        mx, my, nx, ny, nz, *_ = fin_frame(math.cos(gamma[i]), math.sin(gamma[i]),
                                           math.cos(Lam[i]), math.sin(Lam[i]))
        d = tip[i] - R * np.array([mx, my, 0.0])
        out[i] = d[0] * nx + d[1] * ny + d[2] * nz
    return out


def _variable(series, name: str) -> np.ndarray:
    if name not in series:
        raise ParameterError(f"the series has no variable {name!r} (the feathering angle): "
                             "expected an experiment's series")
    return np.asarray(series[name].values, dtype=float)


def _theta(series, side: str, N: int, t, times, breaks) -> np.ndarray:
    """The bending angles at the frames, (n, N) [rad]; (n, 0) for the rigid fin."""
    name = f"theta_{side}"
    have = series[name].sizes.get("segment", 0) if name in series else 0
    if have != N:
        raise ParameterError(f"the series' {name} has {have} segments but options.fin_segments "
                             f"= {N}: give the options the run used")
    if N == 0:
        return np.zeros((times.size, 0))
    v = series[name].transpose("time", "segment").values
    return _at(t, v, times, breaks)


def _limits(fins) -> tuple:
    """Axis limits holding every drawn point of every frame, with a 5 % margin (never zero)."""
    pts = np.concatenate([q.reshape(-1, 3) for f in fins
                          for q in (f.arm, f.outline, f.base[None, :])])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(float(np.max(hi - lo)), 1e-6)
    return tuple((float(a - pad), float(b + pad)) for a, b in zip(lo, hi))


def anchored_frames(fish: Fish, gait: Gait, options: ModelOptions | None = None,
                    n_frames: int = DEFAULT_FRAMES, *, fins: str = "both", n_cycles: int = 5,
                    title: str = "", **solver) -> Frames:
    """Run the anchored experiment on the reference path (:func:`labriform.experiments.anchored`,
    which keeps the series) and return the frames of its last whole cycle.

    The run's output grid has :data:`SAMPLES_PER_FRAME` samples per frame interval (at least the
    reference path's default 200 per second), so the frames' interpolation error is about
    1e-6 rad or less (see the module docstring). ``solver`` keywords go to the reference path.
    """
    n = _check_n_frames(n_frames)
    solver.setdefault("samples_per_second", max(200.0, SAMPLES_PER_FRAME * n / gait.period))
    res = ex.anchored(fish, gait, options, n_cycles=n_cycles, keep_series=True, **solver)
    return fin_frames(res, fish, options, n, fins=fins, title=title)


def write_animation(frames: Frames, path, *, fps: float = 12.0, dpi: float = 100.0,
                    progress=None) -> None:
    """Write the frames as a GIF (Pillow) or an MP4 (ffmpeg), by the path's suffix; drawn by
    :func:`labriform.plots.animate_fins` (which only draws these arrays; ``progress(done, n)``
    after each frame; a GIF over :data:`labriform.plots.GIF_MEMORY_LIMIT` is refused)."""
    from . import plots
    plots.animate_fins(frames, path, fps=fps, dpi=dpi, progress=progress)
