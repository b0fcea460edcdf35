"""The animation's frames (issue 10, must show 7): the fin drawn in a frame is the fin of eqs 8-10
(and of the bending chain) at that frame's time, the right fin mirrors the left, the file holds
the stated number of frames.

The reference formulas are written out here from the paper (eqs 8-10, 32), DESIGN §3 item 14
(half-cosine strokes) and the chain conventions of DESIGN §7 item 4, not taken from
:mod:`labriform.animation` or :mod:`labriform.kinematics`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from labriform import animation as an
from labriform import experiments as ex
from labriform import plots
from labriform.engine.reference import simulate
from labriform.model import Model
from labriform.params import Fin, Fish, Gait, ModelOptions, ParameterError, paper_fish

MIRROR = np.array([1.0, -1.0, 1.0])


# ------------------------------------------------------------------ the paper's formulas
def frame_8_10(g, L):
    """m, n, p of eqs 8-10 (left fin), written out."""
    m = np.array([math.cos(g), math.sin(g), 0.0])
    n = np.array([math.sin(g) * math.cos(L), -math.cos(g) * math.cos(L), -math.sin(L)])
    p = np.array([-math.sin(g) * math.sin(L), math.cos(g) * math.sin(L), -math.cos(L)])
    return m, n, p


def gamma_32(t, f, A):
    """Eq 32: gamma = gamma_A sin(w t) + 90 deg, and its rate."""
    w = 2 * math.pi * f
    return A * math.sin(w * t) + math.pi / 2, A * w * math.cos(w * t)


def gamma_half_cosine(t, gait):
    """DESIGN §3 item 14: the power stroke (T_p) sweeps 90 - A -> 90 + A, the recovery (T_R)
    back, each a half cosine; t = 0 is mid power stroke."""
    T0 = 1 / gait.frequency
    Tp = T0 / (1 + gait.pr)
    TR = T0 - Tp
    tau = (t + Tp / 2) % T0
    A = gait.amplitude
    if tau < Tp:
        return math.pi / 2 - A * math.cos(math.pi * tau / Tp)
    return math.pi / 2 + A * math.cos(math.pi * (tau - Tp) / TR)


def chain_tip(g, L, theta, l1, S, c_tip):
    """Tip of a bent left fin (DESIGN §7 item 4 conventions), relative to its servo base: the
    span axis end and the free edge's tip ``c_tip`` along p."""
    m, n, p = frame_8_10(g, L)
    N = len(theta)
    if N == 0:
        r = (l1 + S) * m
    else:
        ds = S / N
        r = l1 * m
        Th = 0.0
        for th in theta:
            Th += th
            r = r + ds * (math.cos(Th) * m + math.sin(Th) * n)
    return r, r + c_tip * p


# ------------------------------------------------------------------ runs and series
@pytest.fixture(scope="module")
def real_run():
    """JF1 at 2 Hz, P/R = 1, anchored, reference path at its default output grid (200 per
    second): 20 frames per cycle fall on samples (0.025 s = 5 samples), so the frames read
    the model's states with no interpolation."""
    fish = paper_fish("JF1")
    gait = Gait.from_deg(2.0, 25.0, 1.0)
    res = ex.anchored(fish, gait, ModelOptions(), samples_per_second=200.0)
    return fish, gait, res, an.fin_frames(res, fish, ModelOptions(), 20)


def synthetic_series(gait, N, *, t_end, n_samples=401, seed=0):
    """A segmented-fin series: Lambda and theta linear in time (so linear interpolation between
    samples is exact), equal on both fins, with the gait in the attributes."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, t_end, n_samples)
    lam = 0.1 + 0.15 * t / t_end
    a, b = rng.uniform(-0.3, 0.3, N), rng.uniform(-0.3, 0.3, N)
    theta = a[None, :] + b[None, :] * (t[:, None] / t_end)
    ds = xr.Dataset({"Lambda_left": ("time", lam), "Lambda_right": ("time", lam.copy()),
                     "theta_left": (("time", "segment"), theta),
                     "theta_right": (("time", "segment"), theta.copy())},
                    coords={"time": t, "segment": np.arange(1, N + 1)})
    ds.attrs.update(freq_hz=gait.frequency, amplitude_deg=math.degrees(gait.amplitude),
                    pr=gait.pr)
    return ds, (lambda tt: 0.1 + 0.15 * tt / t_end), (lambda tt: a + b * tt / t_end)


# ------------------------------------------------------------------ must show 7: the tip
def test_rigid_tip_drawn_is_eqs_8_10_at_the_frame_time(real_run):
    fish, _, res, fr = real_run
    f = fr.fin("left")
    t_s = res.series["time"].values
    lam_s = res.series["Lambda_left"].values
    base = np.array([0.0, fish.body.c_p, 0.0])
    fin = fish.fin
    fig, show = plots.fin_animation_figure(fr, dpi=30)
    feathered = 0
    try:
        for k, t in enumerate(fr.times):
            i = int(np.argmin(np.abs(t_s - t)))
            assert abs(t_s[i] - t) < 1e-12                      # the frame is a sample
            g, _ = gamma_32(t, 2.0, math.radians(25.0))
            tip, corner = chain_tip(g, lam_s[i], [], fin.l1, fin.S, fin.C)
            np.testing.assert_allclose(f.tip[k], base + tip, rtol=0, atol=1e-12)
            np.testing.assert_allclose(f.corner[k], base + corner, rtol=0, atol=1e-12)
            # the drawn artists carry the same points (mm on the axes)
            art = show(k)["left"]
            xyz = np.array(art["outline"].get_data_3d()).T / 1000.0
            j_tip = fr.fin("left").s.size - 1
            np.testing.assert_allclose(xyz[j_tip], base + tip, rtol=0, atol=1e-12)
            np.testing.assert_allclose(xyz[j_tip + 1], base + corner, rtol=0, atol=1e-12)
            np.testing.assert_allclose(np.array(art["tip"].get_data_3d()).ravel() / 1000.0,
                                       base + tip, rtol=0, atol=1e-12)
            if lam_s[i] > math.radians(10):
                feathered += 1
                # not vacuous: the feathering moves the corner by millimetres
                _, flat = chain_tip(g, 0.0, [], fin.l1, fin.S, fin.C)
                assert np.linalg.norm(corner - flat) > 3e-3
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)
    assert feathered >= 3, "the cycle should show the fin feathered in several frames"


def test_bent_tip_is_the_chain_at_the_frame_time():
    gait = Gait.from_deg(1.5, 30.0, 1.7)                  # asymmetric strokes
    fish = Fish(fin=Fin(planform="trapezoid", C_root=0.025, C_tip=0.012))
    N = 4
    series, lam_of, theta_of = synthetic_series(gait, N, t_end=3.0 / 1.5, n_samples=317)
    fr = an.fin_frames(series, fish, ModelOptions(fin_segments=N), 9)
    base = np.array([0.0, fish.body.c_p, 0.0])
    f = fr.fin("left")
    bent = 0
    for k, t in enumerate(fr.times):
        g = gamma_half_cosine(t, gait)
        th = theta_of(t)
        tip, corner = chain_tip(g, lam_of(t), th, fish.fin.l1, fish.fin.S, 0.012)
        np.testing.assert_allclose(f.tip[k], base + tip, rtol=0, atol=1e-12)
        np.testing.assert_allclose(f.corner[k], base + corner, rtol=0, atol=1e-12)
        np.testing.assert_allclose(f.theta[k], th, rtol=0, atol=1e-12)
        rigid, _ = chain_tip(g, lam_of(t), [], fish.fin.l1, fish.fin.S, 0.012)
        _, n_k, _ = frame_8_10(g, lam_of(t))
        assert f.bend[k] == pytest.approx(float((tip - rigid) @ n_k), abs=1e-12)
        bent += np.linalg.norm(tip - rigid) > 1e-3       # the bending shows
    assert bent == fr.n_frames
    # every hinge lies on the drawn span axis (the outline's stations include the hinges)
    for k in range(fr.n_frames):
        d = np.linalg.norm(f.span[k][None, :, :] - f.hinges[k][:, None, :], axis=2).min(axis=1)
        assert d.max() < 1e-15


def test_straight_chain_is_the_rigid_fin():
    """Two code paths: the chain with theta = 0 against eqs 8-10 (kinematics.point_position)."""
    gait = Gait.from_deg(2.0, 25.0, 1.0)
    series, _, _ = synthetic_series(gait, 6, t_end=1.5)
    flat = series.copy()
    flat["theta_left"] = flat["theta_left"] * 0.0
    flat["theta_right"] = flat["theta_right"] * 0.0
    rigid = series.drop_vars(["theta_left", "theta_right"])
    fish = paper_fish("JF1")
    a = an.fin_frames(flat, fish, ModelOptions(fin_segments=6), 8)
    b = an.fin_frames(rigid, fish, ModelOptions(), 8)
    s_a, s_b = a.fin("left").s, b.fin("left").s
    common = np.isin(s_a, s_b)
    np.testing.assert_allclose(a.fin("left").edge[:, common], b.fin("left").edge, rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(a.fin("left").tip, b.fin("left").tip, rtol=0, atol=1e-15)


# ------------------------------------------------------------------ the right fin mirrors
def test_right_fin_mirrors_the_left_real_run(real_run):
    _, _, _, fr = real_run
    L, R = fr.fin("left"), fr.fin("right")
    for name in ("arm", "outline", "hinges", "tip", "corner"):
        np.testing.assert_array_equal(getattr(R, name), getattr(L, name) * MIRROR)
    assert not L.bend.any() and not R.bend.any()          # a rigid fin does not bend
    assert np.abs(L.outline[..., 1]).min() > 0.0        # the fins sit apart, off the plane


def test_right_fin_mirrors_the_left_bent():
    gait = Gait.from_deg(2.0, 25.0, 0.6)
    series, _, _ = synthetic_series(gait, 3, t_end=1.2, seed=3)
    fr = an.fin_frames(series, paper_fish("JF2"), ModelOptions(fin_segments=3), 7)
    L, R = fr.fin("left"), fr.fin("right")
    np.testing.assert_array_equal(R.outline, L.outline * MIRROR)
    np.testing.assert_array_equal(R.hinges, L.hinges * MIRROR)
    # not vacuous: the bending lifts the tip off the rigid span axis's plane z = 0
    assert np.abs(L.tip[:, 2]).min() > 1e-3


def test_idle_right_fin_rests_at_90_deg():
    gait = Gait.from_deg(2.0, 25.0, 1.0)
    series, _, _ = synthetic_series(gait, 2, t_end=1.0)
    fr = an.fin_frames(series, paper_fish("JF1"), ModelOptions(fin_segments=2), 6,
                       gaits=(gait, None))
    R = fr.fin("right")
    assert R.stroke == ("rest",) * 6
    np.testing.assert_allclose(R.gamma, math.pi / 2, atol=0)
    # the arm points straight out along -j
    np.testing.assert_allclose(R.arm[:, 1] - R.arm[:, 0], [[0.0, -0.01, 0.0]] * 6, atol=1e-16)


# ------------------------------------------------------------------ time, stroke, view
def test_frames_span_one_cycle_from_a_power_stroke_and_label_the_stroke(real_run):
    _, gait, _, fr = real_run
    T0 = 0.5
    assert fr.n_frames == 20 and fr.period == T0
    np.testing.assert_allclose(np.diff(fr.times), T0 / 20, rtol=1e-12)
    # the last whole cycle from a power-stroke start (t = k T0 - T_p / 2) inside the run
    assert fr.t_start + T0 <= 2.625 + 1e-12 and fr.t_start + 2 * T0 > 2.625
    assert ((fr.t_start + gait.T_p / 2) / T0) % 1 == pytest.approx(0.0, abs=1e-12)
    A = math.radians(25.0)
    for k, t in enumerate(fr.times):
        # the power stroke is gamma increasing (DESIGN §2): look just after the frame's time
        rising = gamma_32(t + 1e-6, 2.0, A)[0] > gamma_32(t, 2.0, A)[0]
        assert fr.fin("left").stroke[k] == ("power" if rising else "recovery"), (k, t)
    assert set(fr.fin("left").stroke) == {"power", "recovery"}


def test_view_is_fixed_and_holds_every_point(real_run):
    _, _, _, fr = real_run
    pts = np.concatenate([q.reshape(-1, 3) for f in fr.fins for q in (f.outline, f.arm)])
    for d, (lo, hi) in enumerate(fr.limits):
        assert lo < pts[:, d].min() and pts[:, d].max() < hi
    fig, show = plots.fin_animation_figure(fr, dpi=30)
    ax = fig.axes[0]
    lims = [(ax.get_xlim(), ax.get_ylim(), ax.get_zlim(), ax.elev, ax.azim)]
    show(7)
    lims.append((ax.get_xlim(), ax.get_ylim(), ax.get_zlim(), ax.elev, ax.azim))
    import matplotlib.pyplot as plt
    plt.close(fig)
    assert lims[0] == lims[1]
    np.testing.assert_allclose(lims[0][0], np.array(fr.limits[0]) * 1000)


# ------------------------------------------------------------------ between samples
def test_interpolated_frames_match_the_model_at_the_frame_times():
    """The CLI's path (a dense output grid, frames between its samples) against a run sampled
    exactly at the frame times: the feathering angle within 1e-5 rad (measured: 4e-7 rad at
    2 Hz, P/R = 1.3). At a stroke change (frame 0, the power-stroke start) the frame shows the
    state just after the reset, where the exact run's sample may sit on either side."""
    fish, gait, opts = paper_fish("JF1"), Gait.from_deg(2.0, 25.0, 1.3), ModelOptions()
    res = ex.anchored(fish, gait, opts,
                      samples_per_second=an.SAMPLES_PER_FRAME * 24 / gait.period)
    fr = an.fin_frames(res, fish, opts, 24)
    t_s = res.series["time"].values
    off_grid = [np.abs(t_s - t).min() > 1e-9 for t in fr.times]
    assert sum(off_grid) >= 12, "the frames should fall between samples"
    model = Model(fish, (gait, gait), opts, hold_body=True)
    exact = simulate(model, fr.times[-1] + 1e-3, sample_times=fr.times)
    idx = [int(np.argmin(np.abs(exact.t - t))) for t in fr.times]
    assert np.max(np.abs(exact.t[idx] - fr.times)) < 1e-12
    from labriform.kinematics import stroke_boundaries
    changes = [tb for tb, _ in stroke_boundaries(gait, 0.0, 3.0)]
    inside = [k for k, t in enumerate(fr.times) if min(abs(t - c) for c in changes) > 1e-9]
    assert len(inside) == 23
    err = np.abs(fr.fin("left").Lambda[inside] - exact.y[idx, 6][inside])
    assert err.max() < 1e-5, err.max()
    assert exact.y[idx, 6].max() > math.radians(10)
    assert fr.fin("left").Lambda[0] == 0.0            # reset: on the stopper


def test_a_reset_is_never_blended():
    """Lambda jumps to 0 at the power-stroke start (the reset stopper): frames in the power
    stroke read 0, frames in the recovery the recovery's value, however coarse the samples."""
    gait = Gait.from_deg(2.0, 25.0, 1.0)
    t = np.linspace(0.0, 1.6, 37)                          # samples off the stroke changes
    from labriform.kinematics import in_power_stroke
    lam = np.array([0.0 if in_power_stroke(x, gait) else 0.4 for x in t])
    ds = xr.Dataset({"Lambda_left": ("time", lam), "Lambda_right": ("time", lam)},
                    coords={"time": t}, attrs={"freq_hz": 2.0, "amplitude_deg": 25.0, "pr": 1.0})
    fr = an.fin_frames(ds, paper_fish("JF1"), ModelOptions(), 40)
    for lam_k, stroke in zip(fr.fin("left").Lambda, fr.fin("left").stroke):
        assert lam_k == (0.0 if stroke == "power" else 0.4)


# ------------------------------------------------------------------ the file
def test_gif_has_the_stated_frame_count(real_run, tmp_path):
    from PIL import Image
    fish, _, res, _ = real_run
    fr = an.fin_frames(res, fish, ModelOptions(), 5, fins="left")
    assert [f.side for f in fr.fins] == ["left"]
    an.write_animation(fr, tmp_path / "fin.gif", dpi=25)
    with Image.open(tmp_path / "fin.gif") as im:
        assert im.n_frames == 5


def test_bad_inputs_name_the_field(real_run, tmp_path):
    fish, gait, res, fr = real_run
    for n in (1, 0, 1001, 2.5, True, "24"):
        with pytest.raises(ParameterError, match="n_frames"):
            an.fin_frames(res, fish, ModelOptions(), n)
    with pytest.raises(ParameterError, match="fins = 'right'"):
        an.fin_frames(res, fish, ModelOptions(), 4, fins="right")
    with pytest.raises(ParameterError, match="fin_segments = 4"):
        an.fin_frames(res, fish, ModelOptions(fin_segments=4), 4)
    short = res.series.sel(time=slice(0.0, 0.45))
    with pytest.raises(ParameterError, match="shorter than one"):
        an.fin_frames(short, fish, ModelOptions(), 4)
    # no whole cycle from a power-stroke start (the first is at -T_p / 2): the one that ends
    # at the last sample
    fr1 = an.fin_frames(res.series.sel(time=slice(0.0, 0.625)), fish, ModelOptions(), 5)
    assert fr1.t_start == pytest.approx(0.125, abs=1e-12)
    with pytest.raises(ParameterError, match="keep_series"):
        an.fin_frames(ex.anchored(fish, gait, keep_series=False, n_cycles=1), fish, None, 4)
    with pytest.raises(ParameterError, match="Lambda_left"):
        an.fin_frames(res.series.drop_vars("Lambda_left"), fish, None, 4)
    with pytest.raises(ValueError, match="unknown animation format"):
        an.write_animation(fr, tmp_path / "fin.png")
