"""Matplotlib figures of experiment results. Units converted here, at the edge (deg, cm/s).

Plot functions only draw: they take a result's stored data (its ``series`` Dataset and
metrics, or a Dataset a result computed for its figure, such as
:meth:`labriform.identify.Identification.curves`) and never run the model, so this module
imports nothing of labriform. Nothing in the physics core imports it; result objects call it
from ``plot()``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["plot_swim", "plot_turn", "plot_anchored", "plot_identification", "plot_sensitivity",
           "plot_episode", "new_figure", "fin_animation_figure", "animate_fins",
           "animation_writer_available", "gif_memory", "gif_memory_refusal", "ANIMATION_SIZE",
           "GIF_MEMORY_LIMIT"]


def new_figure(nrows: int = 1, ncols: int = 1, size=(7.0, 4.5), fig=None):
    """A figure with a grid of axes (constrained layout)."""
    if fig is None:
        fig = plt.figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _window(ax, window):
    ax.axvspan(window[0], window[1], color="0.9", zorder=0, label="measurement window")


def plot_swim(res, fig=None):
    """Forward swimming: surge speed, trajectory and feathering angle vs time."""
    ds = res.series
    fig, ax = new_figure(3, 1, size=(7.0, 7.5), fig=fig)
    t = ds["time"].values
    _window(ax[0, 0], res.window)
    ax[0, 0].plot(t, 100 * ds["V_x"].values, lw=0.8, label="$V_x$")
    ax[0, 0].axhline(100 * res.speed_m_s, color="C3", ls="--",
                     label=f"$V_{{mean}}$ = {100 * res.speed_m_s:.2f} cm/s")
    ax[0, 0].set(xlabel="time (s)", ylabel="surge speed (cm/s)")
    ax[0, 0].legend(loc="lower right", fontsize=8)
    ax[1, 0].plot(ds["X"].values, ds["Y"].values, lw=0.8)
    ax[1, 0].set(xlabel="X (m)", ylabel="Y (m)", title="trajectory")
    ax[1, 0].set_aspect("equal", adjustable="datalim")
    _window(ax[2, 0], res.window)
    ax[2, 0].plot(t, np.degrees(ds["Lambda_left"].values), lw=0.8, label="left fin")
    ax[2, 0].set(xlabel="time (s)", ylabel="feathering angle Λ (deg)")
    ax[2, 0].legend(loc="upper right", fontsize=8)
    fig.suptitle(_title(ds, "forward swimming"), fontsize=10)
    return fig


def plot_turn(res, fig=None):
    """Turning: trajectory and yaw rate."""
    ds = res.series
    fig, ax = new_figure(1, 2, size=(9.0, 4.0), fig=fig)
    ax[0, 0].plot(ds["X"].values, ds["Y"].values, lw=0.8)
    ax[0, 0].set(xlabel="X (m)", ylabel="Y (m)",
                 title=f"R = {100 * res.turning_radius_m:.1f} cm, T = {res.turning_period_s:.1f} s")
    ax[0, 0].set_aspect("equal", adjustable="datalim")
    _window(ax[0, 1], res.window)
    ax[0, 1].plot(ds["time"].values, np.degrees(ds["omega"].values), lw=0.8)
    ax[0, 1].set(xlabel="time (s)", ylabel="yaw rate (deg/s)")
    fig.suptitle(_title(ds, "turning, one fin"), fontsize=10)
    return fig


def plot_anchored(res, fig=None):
    """Anchored body: feathering angle history and the per-cycle maxima."""
    ds = res.series
    fig, ax = new_figure(1, 1, size=(7.0, 3.5), fig=fig)
    ax[0, 0].plot(ds["time"].values, np.degrees(ds["Lambda_left"].values), lw=0.9)
    ax[0, 0].set(xlabel="time (s)", ylabel="feathering angle Λ (deg)",
                 title=f"max per cycle: {', '.join(f'{v:.1f}' for v in res.max_feathering_per_cycle_deg)} deg")
    fig.suptitle(_title(ds, "anchored body"), fontsize=10)
    return fig


def _num(v: float, digits: int = 4) -> str:
    if v is None or not math.isfinite(v):
        return "inf" if v == math.inf else "nan"
    return f"{v:.{digits}g}"


def plot_identification(curves: xr.Dataset, fig=None):
    """Data (error bars) vs the fitted model, one panel per (experiment, quantity): the model
    at the measured conditions (crosses) and, where computed, as a curve over frequency with
    its +-1 std band. Draws ``curves``, from :meth:`labriform.identify.Identification.curves`
    (``Identification.plot()`` passes it); runs nothing."""
    ds = curves
    sidx = ds["series_index"].values
    series_panel = list(zip(ds["experiment"].values.tolist(), ds["quantity"].values.tolist()))
    panels = list(dict.fromkeys(series_panel))
    ncols = min(3, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = new_figure(nrows, ncols, size=(4.2 * ncols, 3.4 * nrows), fig=fig)
    for k, (exp, qty) in enumerate(panels):
        ax = axes[k // ncols, k % ncols]
        sc, ylabel = _IDENTIFY_SCALE[qty]
        members = [n for n, pq in enumerate(series_panel) if pq == (exp, qty)]
        for s, n in enumerate(members):
            color = f"C{s % 10}"
            ii = np.flatnonzero(sidx == n)
            f = ds["freq_hz"].values[ii]
            lab = (f"{ds['joint'].values[n]}, {float(ds['amplitude_deg'].values[n]):g} deg, "
                   f"P/R {float(ds['pr'].values[n]):g}")
            ax.errorbar(f, sc * ds["value"].values[ii], yerr=sc * ds["sigma"].values[ii],
                        fmt="o", color=color, capsize=3, label=f"data: {lab}")
            ax.plot(f, sc * ds["model"].values[ii], "x", color="k", ms=7,
                    label="fitted model" if s == 0 else None)
            grid = ds["curve_freq_hz"].values[n]
            if grid.size and np.all(np.isfinite(grid)):
                val, std = ds["curve_model"].values[n], ds["curve_std"].values[n]
                ax.plot(grid, sc * val, "-", color=color, lw=1)
                ax.fill_between(grid, sc * (val - std), sc * (val + std), color=color,
                                alpha=0.2, lw=0)
        ax.set(xlabel="fin-beat frequency (Hz)", ylabel=ylabel, title=f"{exp}")
        ax.legend(fontsize=7)
    for k in range(len(panels), nrows * ncols):
        axes[k // ncols, k % ncols].set_visible(False)
    fitted = ", ".join(f"{n} = {v:.3g} ± {_num(e, 2)}" for n, v, e in
                       zip(ds["parameter"].values.tolist(), ds["fitted_value"].values,
                           ds["fitted_std"].values))
    fig.suptitle(f"identify: {fitted}; $\\chi^2_\\nu$ = {_num(ds.attrs['chi2_reduced'], 3)}",
                 fontsize=9)
    return fig


#: (factor, axis label) of each measured quantity in :func:`plot_identification`
_IDENTIFY_SCALE = {"speed_m_s": (100.0, "speed (cm/s)"), "turning_radius_m": (100.0, "radius (cm)"),
                   "turning_period_s": (1.0, "period (s)"),
                   "max_feathering_deg": (1.0, "max feathering (deg)"),
                   "mean_thrust_n": (1000.0, "mean thrust (mN)")}


def plot_sensitivity(data: dict, ax=None):
    """Sobol' indices as grouped bars: per variable, the first-order ``S1`` and the total
    ``ST`` with their confidence half-widths as error bars. Draws ``data``, the dict of
    :meth:`labriform.sensitivity.SensitivityResult.to_dict` (``indices``: variable -> ``S1``,
    ``S1_conf``, ``ST``, ``ST_conf``; ``metric``, ``confidence``, ``n_evaluations``); runs
    nothing. Draws on ``ax`` if given; returns the figure."""
    names = list(data["indices"])
    if ax is None:
        fig, axes = new_figure(1, 1, size=(max(4.5, 1.1 * len(names) + 2.5), 3.8))
        ax = axes[0, 0]
    else:
        fig = ax.figure
    x = np.arange(len(names))
    w = 0.38
    for k, (key, label, color) in enumerate((("S1", "first order $S_1$", "C0"),
                                             ("ST", "total $S_T$", "C1"))):
        val = np.array([_nan(data["indices"][n][key]) for n in names])
        err = np.array([_nan(data["indices"][n][f"{key}_conf"]) for n in names])
        ax.bar(x + (k - 0.5) * w, val, w, yerr=err, capsize=3, color=color, label=label)
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_xticks(x, names, rotation=30 if len(names) > 5 else 0)
    conf = data.get("confidence", math.nan)
    ax.set(ylabel="Sobol' index",
           ylim=(min(0.0, ax.get_ylim()[0]), max(1.05, ax.get_ylim()[1])))
    ax.legend(fontsize=8)
    ax.set_title(f"sensitivity of {data.get('metric', '?')} ({data.get('experiment', '?')}): "
                 f"{data.get('n_evaluations', '?')} designs, error bars {100 * conf:g} % "
                 "interval", fontsize=9)
    return fig


def _nan(v) -> float:
    return math.nan if v is None else float(v)


def _title(ds, what: str) -> str:
    a = ds.attrs
    return (f"{what}: joint {a.get('joint', '?')}, f = {a.get('freq_hz', math.nan):g} Hz, "
            f"γ_A = {a.get('amplitude_deg', math.nan):g}°, P/R = {a.get('pr', math.nan):g}, "
            f"stopper {a.get('stopper', '?')}, flow {a.get('flow', '?')}")


def plot_front(curves: dict, ax=None, marks: dict | None = None):
    """Pareto fronts in objective space, one colour per model reading (the data of
    :meth:`labriform.optimize.OptimizationResult.front_curves`): the front's designs, their
    5-95 % bands over an identification's parameter uncertainty where given, and optional
    ``marks`` (label -> (x, y), e.g. the paper's joints) as labelled stars."""
    if ax is None:
        fig, ax = new_figure()
        ax = fig.axes[0]
    labels = curves["objectives"]
    for k, f in enumerate(curves["fronts"]):
        pts = np.asarray(f["points"], dtype=float)
        if pts.shape[0] == 0:
            continue
        colour = f"C{k}"
        x = pts[:, 0]
        y = pts[:, 1] if pts.shape[1] > 1 else np.zeros_like(x)
        order = np.argsort(x)
        ax.plot(x[order], y[order], "o-", ms=3, lw=1, color=colour, label=f["label"])
        if f.get("band") is not None:
            bx, by = (np.asarray(b, dtype=float) for b in f["band"])
            ax.errorbar(x, y, xerr=np.abs(bx.T - x), yerr=np.abs(by.T - y), fmt="none",
                        ecolor=colour, alpha=0.3, lw=0.8)
    for name, (x, y) in (marks or {}).items():
        ax.plot([x], [y], "*", ms=11, color="k")
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1] if len(labels) > 1 else "")
    ax.grid(True, alpha=0.3)
    if len(curves["fronts"]) > 1 or marks:
        ax.legend()
    ax.set_title("Pareto front" + ("s" if len(curves["fronts"]) > 1 else ""))
    return ax.figure


def plot_episode(ep, fig=None):
    """A closed-loop episode (:class:`labriform.control.evaluate.Episode`): the track in the
    tank with the targets, the heading and its target, the fins' amplitudes over time."""
    from matplotlib.patches import Circle, Rectangle

    L, W = ep.tank
    if fig is None:
        fig = plt.figure(figsize=(8.0, 8.0), layout="constrained")
    gs = fig.add_gridspec(3, 1, height_ratios=[1.6, 1, 1])
    ax = fig.add_subplot(gs[0])
    ax.add_patch(Rectangle((0, 0), L, W, fill=False, lw=1.5, color="0.3"))
    x, y = ep.pose[:, 0], ep.pose[:, 1]
    ax.plot(x, y, lw=1.0, color="C0", label="track")
    ax.plot(x[:1], y[:1], "o", color="C0", ms=5, label="start")
    ax.plot(x[-1:], y[-1:], "s", color="C3", ms=5, label="end")
    if ep.task == "waypoint":
        for k, (wx, wy) in enumerate(ep.targets):
            done = k < ep.waypoints_reached
            ax.add_patch(Circle((wx, wy), 0.05, fill=False, lw=1.2, color="C2" if done else "C1"))
            ax.annotate(str(k + 1), (wx, wy), ha="center", va="center", fontsize=8)
    elif ep.task == "station":
        ax.add_patch(Circle(tuple(ep.targets), 0.05, fill=False, lw=1.2, color="C1"))
        ax.plot(*ep.targets, "+", color="C1", ms=10, label="station")
    ax.set_xlim(-0.05 * L, 1.05 * L)
    ax.set_ylim(-0.05 * W, 1.05 * W)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    status = ("left the tank" if ep.left_tank else ("success" if ep.success else "time out")
              if ep.task == "waypoint" else "episode over")
    extra = (f", {ep.waypoints_reached}/{ep.waypoints_total} waypoints"
             if ep.task == "waypoint" else "")
    ax.set_title(f"{ep.task}, seed {ep.seed}: {status} at {ep.t[-1]:.1f} s{extra}, "
                 f"path {ep.path_length_m:.2f} m, servo work {ep.energy_j:.2f} J", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")

    ax2 = fig.add_subplot(gs[1])
    ax2.plot(ep.t, np.degrees(np.unwrap(ep.pose[:, 2])), color="C0", lw=1, label="heading psi")
    ax2.plot(ep.t, np.degrees(np.unwrap(ep.pose[:, 2]) + ep.heading_error), color="C1", lw=1,
             ls="--", label="target (psi + heading error)")
    ax2.set_ylabel("heading [deg]")
    ax2.legend(fontsize=7, loc="best")

    ax3 = fig.add_subplot(gs[2], sharex=ax2)
    ts = ep.t[1:]
    for fin, (name, c) in enumerate((("left", "C0"), ("right", "C3"))):
        amp = np.where(ep.rest[:, fin], 0.0, np.degrees(ep.amplitude[:, fin]))
        ax3.step(ts, amp, where="pre", color=c, lw=1, label=f"{name} fin amplitude (0: rests)")
    ax3.set_ylabel("amplitude [deg]")
    ax3.set_xlabel("t [s]")
    f = np.where(ep.rest, np.nan, ep.frequency)
    if np.isfinite(f).any():
        ax3.set_title(f"fin-beat frequency {np.nanmin(f):.2f}-{np.nanmax(f):.2f} Hz; control "
                      "period 0.5 s", fontsize=8)
    ax3.legend(fontsize=7, loc="best")
    return fig


#: the animation formats by file suffix: the matplotlib writer that makes each
ANIMATION_WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}


def animation_writer_available(suffix: str) -> bool:
    """Whether the writer for an animation file suffix (:data:`ANIMATION_WRITERS`) is installed
    (MP4 needs the ffmpeg program; GIF only Pillow)."""
    from matplotlib import animation

    name = ANIMATION_WRITERS.get(suffix.lower())
    return name is not None and animation.writers.is_available(name)


#: the animation's figure size [in]: 640 x 480 pixels at 100 dpi
ANIMATION_SIZE = (6.4, 4.8)
#: the most memory [bytes] a GIF's frames may take: Pillow holds every frame until the file is
#: written, so 1000 frames at 600 dpi would take ~55 GB
GIF_MEMORY_LIMIT = 2 * 2 ** 30
#: bytes per pixel and frame a GIF takes at its peak: the RGB frames (3) and their palette
#: copies made on saving (measured: 500 frames of 1280 x 960 px peaked 3.1 GB above start-up)
GIF_BYTES_PER_PIXEL = 5


def gif_memory(n_frames: int, dpi: float, size=ANIMATION_SIZE) -> int:
    """The peak bytes a GIF of ``n_frames`` frames at ``dpi`` holds before it is written."""
    return int(n_frames) * round(size[0] * dpi) * round(size[1] * dpi) * GIF_BYTES_PER_PIXEL


def fin_animation_figure(frames, dpi: float = 100.0, size=ANIMATION_SIZE):
    """A 3-D figure of the fins and its frame setter: ``(fig, show)``, where ``show(k)`` puts
    frame ``k`` on the figure and returns its artists by fin side (``"arm"``, ``"span"``,
    ``"outline"``, ``"hinges"``, ``"tip"`` lines, ``"surface"``) and ``"label"``.

    Draws the arrays of ``frames`` (:class:`labriform.animation.Frames`: times, each fin's arm,
    span axis, outline, hinges and tip in the body frame [m], stroke names, feathering angle
    [rad], the segmented fin's tip bend [m]), shown in mm and deg; fixed camera and axis
    limits (``frames.limits``), equal scales.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    mm = 1000.0
    fig = plt.figure(figsize=size, dpi=dpi)
    ax = fig.add_axes((0.02, 0.05, 0.96, 0.85), projection="3d")
    (x0, x1), (y0, y1), (z0, z1) = ((mm * a, mm * b) for a, b in frames.limits)
    ax.set(xlim=(x0, x1), ylim=(y0, y1), zlim=(z0, z1), xlabel="x forward (mm)",
           ylabel="y left (mm)", zlabel="z up (mm)")
    ax.set_box_aspect((x1 - x0, y1 - y0, z1 - z0), zoom=1.1)
    ax.view_init(elev=22.0, azim=-58.0)      # a fixed camera, from behind the left fin
    ax.tick_params(labelsize=6)
    bases = np.array([f.base for f in frames.fins]) * mm
    ax.plot(bases[:, 0], bases[:, 1], bases[:, 2], "ks", ms=4)
    if len(frames.fins) > 1:                 # the body's lateral axis between the servo bases
        ax.plot(bases[:, 0], bases[:, 1], bases[:, 2], color="0.5", lw=1, ls="--")
    colors = {"left": "C0", "right": "C3"}
    art = {}
    for f in frames.fins:
        col = colors.get(f.side, "C2")
        surf = Poly3DCollection([mm * f.outline[0]], facecolor=col, alpha=0.3, edgecolor="none")
        ax.add_collection3d(surf)
        art[f.side] = {
            "surface": surf,
            "arm": ax.plot([], [], [], color="k", lw=2.5, solid_capstyle="round")[0],
            "outline": ax.plot([], [], [], color=col, lw=1.2)[0],
            "span": ax.plot([], [], [], color=col, lw=2.0)[0],
            "hinges": ax.plot([], [], [], "o", color=col, ms=2.5)[0],
            "tip": ax.plot([], [], [], "*", color="k", ms=6)[0],
        }
    label = fig.text(0.02, 0.96, "", fontsize=9, va="top", family="monospace")
    if frames.title:
        fig.text(0.02, 0.02, frames.title, fontsize=6, va="bottom", wrap=True)
    art["label"] = label

    def show(k: int):
        for f in frames.fins:
            a = art[f.side]
            for name in ("arm", "outline", "span", "hinges"):
                q = mm * getattr(f, name)[k]
                a[name].set_data_3d(q[:, 0], q[:, 1], q[:, 2])
            q = mm * f.tip[k]
            a["tip"].set_data_3d([q[0]], [q[1]], [q[2]])
            a["surface"].set_verts([mm * f.outline[k]])
        t = float(frames.times[k])
        phase = (t - frames.t_start) / frames.period
        strokes = {f.stroke[k] for f in frames.fins}
        stroke = (f"{frames.fins[0].stroke[k]} stroke" if len(strokes) == 1 else
                  ", ".join(f"{f.side} {f.stroke[k]}" for f in frames.fins))
        lam = "  ".join(f"Λ{f.side[0].upper()} = {math.degrees(f.Lambda[k]):5.1f}°"
                        + (f", tip bend {mm * f.bend[k]:+.2f} mm" if frames.n_segments else "")
                        for f in frames.fins)
        label.set_text(f"t = {t:.3f} s ({phase:.2f} T0)  {stroke}\n{lam}")
        return art

    show(0)
    return fig, show


def animate_fins(frames, path, *, fps: float = 12.0, dpi: float = 100.0,
                 progress=None) -> None:
    """Write the fin animation of ``frames`` (see :func:`fin_animation_figure`) to ``path``: a
    GIF (Pillow) or an MP4 (ffmpeg), one image per frame, ``fps`` frames per second;
    ``progress(done, n)`` after each frame. A GIF whose frames would take more than
    :data:`GIF_MEMORY_LIMIT` in memory is refused (ValueError) before anything is drawn; an
    MP4 streams its frames to ffmpeg."""
    from pathlib import Path

    from matplotlib import animation

    suffix = Path(path).suffix.lower()
    if suffix not in ANIMATION_WRITERS:
        raise ValueError(f"path {str(path)!r} is invalid: unknown animation format "
                         f"{suffix or '(no suffix)'!r}; valid: gif, mp4")
    if not animation_writer_available(suffix):
        raise ValueError(f"path {str(path)!r} is invalid: writing {suffix} needs ffmpeg, which "
                         "is not installed; write a .gif instead")
    why = gif_memory_refusal(suffix, frames.n_frames, dpi, "frames", "dpi")
    if why is not None:
        raise ValueError(why)
    fig, show = fin_animation_figure(frames, dpi=dpi)
    try:
        writer = (animation.PillowWriter(fps=fps) if suffix == ".gif"
                  else animation.FFMpegWriter(fps=fps))
        with writer.saving(fig, str(path), dpi):
            for k in range(frames.n_frames):
                show(k)
                writer.grab_frame()
                if progress is not None:
                    progress(k + 1, frames.n_frames)
    finally:
        plt.close(fig)


def gif_memory_refusal(suffix: str, n_frames: int, dpi: float, frames_name: str,
                       dpi_name: str) -> str | None:
    """Why an animation file of ``suffix`` with ``n_frames`` at ``dpi`` is refused -- a GIF
    over :data:`GIF_MEMORY_LIMIT`, naming the two inputs as the caller spelt them, with the
    most frames its ``dpi`` allows -- or None (an MP4 is streamed: never refused here)."""
    if suffix.lower() != ".gif" or gif_memory(n_frames, dpi) <= GIF_MEMORY_LIMIT:
        return None
    w, h = round(ANIMATION_SIZE[0] * dpi), round(ANIMATION_SIZE[1] * dpi)
    most = GIF_MEMORY_LIMIT // (w * h * GIF_BYTES_PER_PIXEL)
    return (f"{frames_name} {n_frames} with {dpi_name} {dpi:g} is invalid: a GIF holds every "
            f"frame in memory until it is written: {n_frames} frames of {w} x {h} px would take "
            f"{gif_memory(n_frames, dpi) / 1e9:.1f} GB, allowed at most "
            f"{GIF_MEMORY_LIMIT / 1e9:.1f} GB (at {dpi:g} dpi at most {most} frames): lower "
            f"{frames_name} or {dpi_name}, or write an .mp4 (ffmpeg streams it)")
