"""What every study shares: the result type, grid resolutions and the joint-by-frequency sweep.

A study is a function that evaluates the model on a grid (through :func:`labriform.evaluate`,
so the fast engine runs it) and returns a :class:`StudyResult`: a labelled Dataset, a figure and
a caption. Grid sizes come from a :class:`Resolution`; :data:`FULL` regenerates the paper's
figures, :data:`QUICK` is a coarse run for tests and previews.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
import xarray as xr

from .._version import __version__
from ..params import FeatheringJoint, Fish, Gait, ModelOptions, joint_preset, paper_fish
from ..sweep import evaluate_points

__all__ = ["StudyResult", "Resolution", "FULL", "QUICK", "RESOLUTIONS", "Progress",
           "AMPLITUDE_DEG", "SERVO_RATE_LIMIT_DEG_S", "VALIDATION_RANGE_HZ", "TABLE2_FREQS",
           "JF4_ALT", "forward_by_joint", "stage_progress", "study_attrs", "options_attrs", "options_text", "frange"]

#: fin-beat amplitude gamma_A of every study [deg] — paper sections 4.2 and 4.4
AMPLITUDE_DEG = 25.0
#: servo rate limit of the paper's Traxxas 2065 servos [deg/s] — section 4.1
SERVO_RATE_LIMIT_DEG_S = 200.0
#: the experimentally tested range of fin-beat frequency [Hz] — sections 4.4, 5 ("the
#: experimental limit for the actuation frequency is 2 Hz")
VALIDATION_RANGE_HZ = (0.5, 2.0)
#: Table 2's frequencies [Hz]
TABLE2_FREQS = tuple(0.75 + 0.25 * k for k in range(10))

#: progress callback of a study: (designs done, designs in this study)
Progress = Callable[[int, int], None]


def stage_progress(progress: Progress | None, sizes: Sequence[int]) -> list[Progress | None]:
    """Split one study's progress over several evaluate calls of the given sizes.

    Returns one callback per call; each reports (done so far in the study, study total).
    """
    if progress is None:
        return [None] * len(sizes)
    total = int(sum(sizes))
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
    return [(lambda i, n, o=int(o): progress(o + i, total)) for o in offsets]


def frange(start: float, stop: float, step: float) -> tuple[float, ...]:
    """``start, start + step, ..., stop`` (inclusive), rounded to 1e-9 so grids share values."""
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    return tuple(round(start + k * step, 9) for k in range(n))


@dataclass(frozen=True)
class Resolution:
    """Grid sizes of the studies. Frequencies in Hz, times in s, spring constants in N m/rad.

    Attributes
    ----------
    freqs : frequencies of the joint comparisons (figs 13–15, Table 2 is taken from them)
    validation_freqs : frequencies of the JF1 validation figures 9–12
    tp : power-stroke times T_p of fig 8
    prs : rigid-joint P/R ratios of fig 8
    map_freqs, map_ks : the efficiency map of fig 16 (frequency x K_S)
    option_freqs : frequencies of the model-option comparison
    table_freqs : Table 2's frequencies (added to ``freqs``)
    design_budget, geometry_budget : designs the optimiser evaluates per stopper reading in the
        design study, over depth x frequency and over the full joint geometry
    design_pop : its population per generation
    fin_moduli, fin_freqs : the fin study's flexible-fin grid, Young's modulus E_f [Pa] x
        frequency (DESIGN §7 item 4; issue 10)
    fin_segments : segments of the flexible fin in the fin study
    fin_tapers : taper ratios C_tip / C_root of the fin study's trapezoids at the paper's area
    """

    name: str
    freqs: tuple[float, ...]
    validation_freqs: tuple[float, ...]
    tp: tuple[float, ...]
    prs: tuple[float, ...]
    map_freqs: tuple[float, ...]
    map_ks: tuple[float, ...]
    option_freqs: tuple[float, ...]
    table_freqs: tuple[float, ...] = TABLE2_FREQS
    design_budget: int = 120
    geometry_budget: int = 120
    design_pop: int = 20
    fin_moduli: tuple[float, ...] = (2e6, 2e7, 2e8, 2e9)
    fin_freqs: tuple[float, ...] = (1.0, 2.0)
    fin_segments: int = 4
    fin_tapers: tuple[float, ...] = (0.25, 1.0, 2.0)

    def joint_freqs(self) -> tuple[float, ...]:
        """``freqs`` with Table 2's and the validation frequencies merged in, sorted."""
        return tuple(sorted(set(self.freqs) | set(self.table_freqs) | set(self.validation_freqs)))


FULL = Resolution(
    name="full",
    freqs=frange(0.5, 3.0, 0.0625),
    validation_freqs=frange(0.5, 2.0, 0.0625),
    tp=frange(0.2, 1.2, 0.025),
    prs=(1.0, 2.0, 3.0, 4.0, 5.0),
    map_freqs=frange(0.5, 3.0, 0.0625),
    map_ks=tuple(float(k) for k in np.geomspace(1e-7, 1e-2, 61)),
    option_freqs=frange(0.5, 3.0, 0.125),
    design_budget=600,
    geometry_budget=1000,
    design_pop=40,
    fin_moduli=tuple(float(e) for e in np.geomspace(1e6, 1e10, 13)),
    fin_freqs=(0.5, 1.0, 1.5, 2.0, 2.5, 3.0),
    fin_tapers=(0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0),
)

QUICK = Resolution(
    name="quick",
    freqs=(0.5, 1.0, 2.0, 3.0),
    validation_freqs=(0.5, 1.0, 2.0),
    tp=(0.25, 0.5, 1.0),
    prs=(1.0, 2.0, 4.0),
    map_freqs=(0.5, 1.5, 3.0),
    map_ks=(1e-5, 1e-4, 1e-3, 1e-2),
    option_freqs=(1.0, 2.0),
    table_freqs=(1.0, 2.0, 3.0),
)

RESOLUTIONS = {r.name: r for r in (FULL, QUICK)}


@dataclass
class StudyResult:
    """One study: its data, its figure and a caption.

    Attributes
    ----------
    key : str
        File stem, e.g. ``"fig13"`` or ``"table2"``.
    title : str
        One line naming what the paper shows there.
    data : xarray.Dataset
        The study's labelled data, SI units (efficiency as a fraction) with units in attrs.
    figure : matplotlib.figure.Figure or None
    caption : str
        What the figure shows, with the model options used.
    """

    key: str
    title: str
    data: xr.Dataset
    figure: object | None
    caption: str
    extra: dict = field(default_factory=dict)


def options_attrs(options: ModelOptions) -> dict:
    """Model options as netCDF-safe attributes ``option_<name>``."""
    return {f"option_{k}": ("none" if v is None else v) for k, v in asdict(options).items()}


def options_text(options: ModelOptions) -> str:
    """Model options in one line, for captions."""
    lim = options.servo_rate_limit
    lim = "off" if lim is None else f"{math.degrees(lim):g} deg/s"
    return (f"stopper = {options.stopper}, flow = {options.flow}, aoa = {options.aoa}, "
            f"body moment = {options.body_moment}, servo rate limit {lim}, "
            f"quadrature {options.n_span} x {options.n_chord}")


def study_attrs(key: str, options: ModelOptions, engine: str, **extra) -> dict:
    """Provenance shared by every study Dataset: study, version, engine, gait amplitude, the
    model options (``option_*``) and the robot's body, fin and fluid parameters (SI)."""
    fish = paper_fish("JF1")
    # the scalar parameters (the planform's name and chord table are the fin study's to record)
    robot = {k: float(v) for group in (fish.body, fish.fin, fish.fluid)
             for k, v in asdict(group).items() if k not in ("planform", "chord_table")}
    return {"study": key, "labriform_version": __version__, "engine": engine,
            "amplitude_deg": AMPLITUDE_DEG, **robot, **options_attrs(options), **extra}


#: JF4 with K_D read as 6.4e-4 N m s instead of the printed 6.4e-3 (kappa then equals JF1's
#: order of magnitude) — the suspected misprint of DESIGN §3 item 13, shown beside the preset
JF4_ALT = FeatheringJoint(K_S=0.0018, K_D=6.4e-4, name="JF4 (K_D = 6.4e-4)")


def _joint(j: str | FeatheringJoint) -> FeatheringJoint:
    obj = joint_preset(j) if isinstance(j, str) else j
    if not isinstance(obj, FeatheringJoint):
        raise ValueError(f"forward_by_joint takes feathering joints, got {obj.name!r}")
    return obj


def forward_by_joint(joints: Sequence[str | FeatheringJoint], freqs: Sequence[float], *,
                     options: ModelOptions | None = None, engine: str = "fast",
                     progress: Progress | None = None, fish: Fish | None = None) -> xr.Dataset:
    """Forward swimming of each feathering joint over fin-beat frequency (P/R = 1).

    ``joints`` are preset names (``"JF1"``..``"JF4"``) or :class:`FeatheringJoint` objects
    (labelled by their ``name``). One batched :func:`labriform.evaluate_points` call over every
    (joint, frequency) pair. ``fish`` (default: the paper's robot) supplies everything but the
    joint (e.g. a fin of another planform or flexibility).

    Returns
    -------
    xarray.Dataset
        Dims ``(joint, freq)``; the forward metrics of :data:`labriform.designspace.METRICS`, and
        coordinates ``K_S``, ``K_D`` per joint.
    """
    options = options or ModelOptions()
    objs = [_joint(j) for j in joints]
    labels = [j if isinstance(j, str) else j.name for j in joints]
    freqs = np.asarray(freqs, dtype=float)
    ks = np.repeat([j.K_S for j in objs], freqs.size)
    kd = np.repeat([j.K_D for j in objs], freqs.size)
    ff = np.tile(freqs, len(objs))
    flat = evaluate_points({"K_S": ks, "K_D": kd, "freq": ff}, fish=fish or paper_fish("JF1"),
                           gait=Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0), options=options,
                           experiment="forward", engine=engine, progress=progress)
    shape = (len(objs), freqs.size)
    data = {k: (("joint", "freq"), flat[k].values.reshape(shape), flat[k].attrs)
            for k in flat.data_vars}
    ds = xr.Dataset(data, coords={
        "joint": ("joint", labels),
        "freq": ("freq", freqs, {"units": "Hz", "long_name": "fin-beat frequency"}),
        "K_S": ("joint", [j.K_S for j in objs], {"units": "N m/rad"}),
        "K_D": ("joint", [j.K_D for j in objs], {"units": "N m s/rad"}),
    })
    ds.attrs.update(study_attrs("forward_by_joint", options, flat.attrs.get("engine", engine)))
    return ds
