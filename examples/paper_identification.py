"""The paper's identification procedure (Behbahani & Tan 2016, section 4.2), on the bundled
synthetic tank data, then predictions of held-out joints and experiments.

1. **Body coefficients** ``C_D, C_L, C_M`` from the rigid-joint runs at P/R = 2 (power stroke
   T_p = 0.5 s and 0.3 s, amplitude 25 deg): forward speed, turning radius and turning period.
   With a rigid joint the joint parameters play no part, so the body is identified alone;
   forward speed fixes ``C_D`` (straight swimming has no lift or yaw), turning then ``C_L``
   and ``C_M``.
2. **Joint coefficients** ``K_S, K_D`` of JF1 from its forward speeds at 1, 1.5 and 2 Hz, on
   the body of stage 1 (as the paper does: the stage-2 errors are conditional on it).
3. **Check**: all five parameters fitted at once to the same nine rows, from the two-stage
   values. It should land on the same values; its covariance also carries the body's
   uncertainty into the joint's (the stage-2 errors are conditional on the stage-1 body).
4. **Prediction** of rows no fit used: JF1 turning and anchored feathering angle, JF2 and JF3
   forward speeds (their K_S, K_D scaled from the fitted JF1 by eq 33, as the presets are),
   and a rigid P/R = 3 run, each with its linearised standard deviation from the five-
   parameter covariance, compared with the "measurement".

Finding: in this model ``C_L`` is *not* identifiable from these runs. The turning period does
not depend on it at all (the yaw equation, eq 25, has no lift moment) and the turning radius
hardly (elasticity ~0.01, against ~0.5 for ``C_D`` and ``C_M``), so the fit reports it as not
identified rather than returning the paper's confident 4.86; it barely matters for any
prediction either.

The data were made by the model at known values (``examples/make_synthetic_data.py``), so the
script also says whether each fitted value is within its reported uncertainty of the truth.
The same two stages on the command line::

    D=$(python -c "import labriform.measurements as m; print(m.bundled_path())")
    labriform identify $D --joint rigid --select pr=2 --fit C_D,C_L,C_M --out body.toml
    labriform identify $D --joint JF1 --select experiment=forward --fit K_S,K_D \
        --config body.toml --out fitted.toml

Usage: ``python examples/paper_identification.py [--engine fast|reference] [--plot FILE.png]``
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from labriform.fitting import predict
from labriform.identify import MeasurementModel, identify
from labriform.io import load_config
from labriform.measurements import MeasurementSet, bundled_path, load_measurements
from labriform.params import joint_preset, paper_fish


def rows(data: MeasurementSet, **want) -> MeasurementSet:
    """The rows whose fields equal ``want`` (e.g. ``joint="rigid", pr=2.0``)."""
    return MeasurementSet(tuple(m for m in data
                                if all(getattr(m, k) == v for k, v in want.items())),
                          data.source)


def report(title: str, ident, truth: dict) -> None:
    fit = ident.fit
    print(f"\n{title}: {len(ident.data)} measurements, {fit.nfev} batched model evaluations "
          f"({fit.n_model_points} parameter vectors), {fit.elapsed_s:.1f} s")
    print(f"  {'name':<5} {'fitted':>11} {'std':>9} {'true':>10} {'(fit-true)/std':>15}")
    for j, n in enumerate(fit.names):
        pull = (fit.values[j] - truth[n]) / fit.std[j]
        print(f"  {n:<5} {fit.values[j]:>11.4g} {fit.std[j]:>9.2g} {truth[n]:>10.4g} "
              f"{pull:>15.2f}")
    print("  correlation: " + ", ".join(f"{fit.names[a]}-{fit.names[b]} "
                                         f"{fit.correlation[a, b]:+.3f}"
                                         for a in range(len(fit.names))
                                         for b in range(a + 1, len(fit.names))))
    print(f"  chi2_reduced = {fit.chi2_reduced:.3g} (dof {fit.dof})")
    for w in fit.warnings:
        print(f"  WARNING: {w}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="the paper's two-stage identification")
    ap.add_argument("--engine", default="fast", choices=("fast", "reference"))
    ap.add_argument("--plot", help="figure of the held-out predictions (PNG)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    data = load_measurements(bundled_path())
    truth_cfg = load_config(bundled_path("paper_synthetic_truth.toml"))
    truth = {"C_D": truth_cfg.fish.body.C_D, "C_L": truth_cfg.fish.body.C_L,
             "C_M": truth_cfg.fish.body.C_M, "K_S": truth_cfg.fish.joint.K_S,
             "K_D": truth_cfg.fish.joint.K_D}

    # stage 1: the body, from rigid P/R = 2 forward and turning runs (paper section 4.2)
    body_rows = rows(data, joint="rigid", pr=2.0)
    body = identify(body_rows, ("C_D", "C_L", "C_M"), fish=paper_fish("rigid"),
                    engine=args.engine)
    report("stage 1, body coefficients (rigid joint, P/R = 2)", body, truth)

    # stage 2: JF1's spring and damper from forward speeds at 1, 1.5, 2 Hz, on the fitted body
    joint_rows = rows(data, joint="JF1", experiment="forward")
    fish1 = replace(body.fish, joint=joint_preset("JF1"))
    joint = identify(joint_rows, ("K_S", "K_D"), fish=fish1, engine=args.engine)
    report("stage 2, JF1 joint coefficients (forward speed, 1-2 Hz)", joint, truth)

    # check: all five at once from the same nine rows, started at the two-stage values; its
    # covariance also carries the body's uncertainty into the joint's (the two-stage errors
    # are conditional on the stage-1 body)
    names5 = ("C_D", "C_L", "C_M", "K_S", "K_D")
    both = MeasurementSet(body_rows.items + joint_rows.items, data.source)
    start5 = dict(zip(body.fit.names, body.fit.values)) | dict(zip(joint.fit.names,
                                                                   joint.fit.values))
    allfit = identify(both, names5, fish=fish1, start=start5, engine=args.engine)
    report("check: all five parameters from the same rows at once", allfit, truth)

    # prediction of the held-out rows with the fitted model, +- its linearised std
    used = {m.row for m in both}
    held = MeasurementSet(tuple(m for m in data if m.row not in used), data.source)
    jf1 = joint_preset("JF1")
    print("\nprediction of held-out rows (five-parameter fit +- its linearised std; JF2, JF3 "
          "with K_S, K_D scaled from the fitted JF1 by eq 33)")
    print(f"  {'row':>3} {'condition':<48} {'measured':>10} {'predicted':>10} {'pred std':>9} "
          f"{'z':>6}")
    preds = []
    for label in held.joints:
        sub = rows(held, joint=label)
        ratio = np.ones(5)
        if label in ("JF2", "JF3"):
            ratio[3:] = joint_preset(label).K_S / jf1.K_S
        model = MeasurementModel(sub, names5, fish=allfit.fish, engine=args.engine,
                                 allow_unused=True)
        val, std = predict(allfit.fit, lambda X, m=model, r=ratio: m(np.asarray(X) * r),
                           vectorized=True)
        for m, v, s in zip(sub, val, std):
            preds.append((m, v, s, (m.value - v) / math.hypot(m.std, s)))
    for m, v, s, z in sorted(preds, key=lambda t: t[0].row):
        print(f"  {m.row:>3} {m.label():<48} {m.value:>10.4g} {v:>10.4g} {s:>9.2g} {z:>6.2f}")
    zs = np.array([p[3] for p in preds])
    print(f"  {np.mean(np.abs(zs) < 2):.0%} of {zs.size} held-out rows within 2 combined std "
          f"(measurement and prediction); rms z = {np.sqrt(np.mean(zs ** 2)):.2f}")
    print(f"\ntotal {time.perf_counter() - t0:.1f} s (engine {args.engine})")

    if args.plot:
        from labriform.plots import new_figure
        fig, ax = new_figure(1, 1, size=(6, 4))
        a = ax[0, 0]
        a.errorbar([p[0].value for p in preds], [p[1] for p in preds],
                   xerr=[p[0].std for p in preds], yerr=[p[2] for p in preds], fmt="o")
        a.set(xscale="log", yscale="log", xlabel="measured (SI / deg)", ylabel="predicted",
              title="held-out rows: prediction from the two-stage fit")
        lim = [min(a.get_xlim()[0], a.get_ylim()[0]), max(a.get_xlim()[1], a.get_ylim()[1])]
        a.plot(lim, lim, "k--", lw=0.8)
        fig.savefig(args.plot, dpi=120)
        print(f"figure written to {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
