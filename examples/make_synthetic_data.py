"""Make the bundled synthetic tank data set ``labriform/data/paper_synthetic.csv``.

The data are made by the model itself (reference path by default: the yardstick of DESIGN §4)
at parameter values deliberately *away* from the paper's (so a fit has to move to find them),
with Gaussian measurement noise of a stated relative standard deviation, the std column
saying so, as if each row were the mean of the paper's 10 repeats. The conditions follow the
paper's section 4.2 procedure, plus rows held out to test the fitted model's predictions:

* stage 1, body coefficients: rigid joint, P/R = 2, 25 deg, power stroke T_p = 0.5 s and
  0.3 s (f = 1 / (3 T_p) = 0.667 and 1.111 Hz), forward speed, turning radius and period;
* stage 2, joint coefficients: JF1, P/R = 1, forward speed at 1, 1.5, 2 Hz;
* held out: JF1 turning radius and period and anchored maximum feathering angle at 1, 1.5,
  2 Hz (section 4.4, figs 9–12); JF2 and JF3 forward speed at 1, 1.5, 2 Hz (section 5; their
  true K_S, K_D scale from the true JF1 by eq 33, as the presets do); rigid P/R = 3 forward
  speed at T_p = 0.3 s (fig 8).

The true values are written in the CSV's header comment and, as a config file ``--config``
accepts, in ``labriform/data/paper_synthetic_truth.toml`` (joint JF1).

Usage::

    python examples/make_synthetic_data.py [--engine reference|fast] [--seed 2016] [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from labriform import __version__
from labriform.io import write_config
from labriform.measurements import Measurement, MeasurementSet, write_measurements
from labriform.params import FeatheringJoint, Gait, ModelOptions, joint_preset, paper_fish
from labriform.sweep import evaluate_points

#: the "tank": body coefficients and JF1 joint away from the paper's (0.42, 4.86, 7.6e-4;
#: 1.31e-4, 4.64e-5)
TRUE_BODY = {"C_D": 0.50, "C_L": 4.2, "C_M": 9.0e-4}
TRUE_JF1 = {"K_S": 1.8e-4, "K_D": 3.5e-5}
#: relative measurement standard deviation per quantity (of a 10-repeat mean)
REL_STD = {"speed_m_s": 0.02, "turning_radius_m": 0.03, "turning_period_s": 0.03,
           "max_feathering_deg": 0.03}
SEED = 2016
AMP = 25.0
F_RIGID = (1 / 1.5, 1 / 0.9)         # P/R = 2, T_p = 0.5 s and 0.3 s
F_JOINT = (1.0, 1.5, 2.0)

#: (role, experiment, joint, freq_hz, pr, quantity)
CONDITIONS = (
    [("body", "forward", "rigid", f, 2.0, "speed_m_s") for f in F_RIGID]
    + [("body", "turning", "rigid", f, 2.0, q) for f in F_RIGID
       for q in ("turning_radius_m", "turning_period_s")]
    + [("joint", "forward", "JF1", f, 1.0, "speed_m_s") for f in F_JOINT]
    + [("held out", "turning", "JF1", f, 1.0, q) for f in F_JOINT
       for q in ("turning_radius_m", "turning_period_s")]
    + [("held out", "anchored", "JF1", f, 1.0, "max_feathering_deg") for f in F_JOINT]
    + [("held out", "forward", j, f, 1.0, "speed_m_s") for j in ("JF2", "JF3") for f in F_JOINT]
    + [("held out", "forward", "rigid", 1 / 1.2, 3.0, "speed_m_s")]
)


def true_joint(label: str):
    """The tank's joint of a label: JF1 as TRUE_JF1; JF2, JF3 scaled from it by eq 33."""
    if label == "rigid":
        return joint_preset("rigid")
    ratio = joint_preset(label).K_S / joint_preset("JF1").K_S
    return FeatheringJoint(K_S=TRUE_JF1["K_S"] * ratio, K_D=TRUE_JF1["K_D"] * ratio, name=label)


def true_fish(label: str):
    return paper_fish(true_joint(label)).replace(**TRUE_BODY)


def make(seed: int = SEED, engine: str = "reference", progress: bool = True
         ) -> tuple[MeasurementSet, np.ndarray]:
    """The synthetic measurements (noisy) in :data:`CONDITIONS` order, and the exact model
    values they were made from."""
    rng = np.random.default_rng(seed)
    groups: dict[tuple[str, str], list[int]] = {}
    for i, (_, exp, joint, *_r) in enumerate(CONDITIONS):
        groups.setdefault((exp, joint), []).append(i)
    exact = np.full(len(CONDITIONS), np.nan)
    for (exp, joint), idx in groups.items():
        t = time.perf_counter()
        sweep_exp = {"turning": "turn"}.get(exp, exp)
        ds = evaluate_points({"freq": [CONDITIONS[i][3] for i in idx],
                              "amplitude": [AMP] * len(idx),
                              "pr": [CONDITIONS[i][4] for i in idx]},
                             fish=true_fish(joint), gait=Gait(), options=ModelOptions(),
                             experiment=sweep_exp, engine=engine)
        for k, i in enumerate(idx):
            exact[i] = float(ds[CONDITIONS[i][5]].values[k])
        if progress:
            print(f"  {exp:<9} {joint:<6} {len(idx):>2} runs  {time.perf_counter() - t:6.1f} s")
    items = []
    for i, (_, exp, joint, f, pr, q) in enumerate(CONDITIONS):
        std = REL_STD[q] * abs(exact[i])
        items.append(Measurement(exp, joint, round(f, 6), AMP, pr, q,
                                 float(f"{exact[i] + std * rng.standard_normal():.5g}"),
                                 float(f"{std:.3g}")))
    return MeasurementSet(tuple(items), "paper_synthetic.csv"), exact


def header(seed: int, engine: str) -> str:
    n_lines = 6  # the comment lines below; the CSV header is line 7, data from line 8
    roles = {}
    for k, c in enumerate(CONDITIONS):
        roles.setdefault(c[0], []).append(n_lines + 2 + k)
    span = {r: f"rows (lines) {v[0]}-{v[-1]}" for r, v in roles.items()}
    lines = [
        f"Synthetic tank data made by the labriform {__version__} model "
        f"(examples/make_synthetic_data.py, engine {engine}, seed {seed}), default model options.",
        "True values (away from the paper's): "
        + ", ".join(f"{k} = {v:g}" for k, v in TRUE_BODY.items()) + "; JF1 "
        + ", ".join(f"{k} = {v:g}" for k, v in TRUE_JF1.items())
        + "; JF2, JF3 scaled from JF1 by eq 33 (as the presets). Also in paper_synthetic_truth.toml.",
        "Noise: value = model + std * N(0, 1), std = "
        + ", ".join(f"{100 * v:g} % ({k})" for k, v in REL_STD.items()) + " of the model value.",
        f"Stage 1 (body C_D, C_L, C_M): rigid, P/R = 2, T_p = 0.5 and 0.3 s: {span['body']}.",
        f"Stage 2 (joint K_S, K_D): JF1 forward speed at 1, 1.5, 2 Hz: {span['joint']}.",
        f"Held out for prediction: JF1 turning and anchored, JF2/JF3 forward, rigid P/R = 3: "
        f"{span['held out']}.",
    ]
    assert len(lines) == n_lines
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", default="reference", choices=("reference", "fast"))
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).resolve().parents[1] / "src" / "labriform" / "data")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    data, _ = make(args.seed, args.engine)
    csv_path = write_measurements(args.out / "paper_synthetic.csv", data,
                                  header(args.seed, args.engine))
    toml_path = write_config(args.out / "paper_synthetic_truth.toml", true_fish("JF1"), None,
                             ModelOptions(), "True parameters of labriform/data/"
                             "paper_synthetic.csv (examples/make_synthetic_data.py)")
    print(f"wrote {csv_path} ({len(data)} rows) and {toml_path} in "
          f"{time.perf_counter() - t:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
