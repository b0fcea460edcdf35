"""Fast batched engine: many designs at once, with the reference path's numbers (DESIGN §4).

:func:`labriform.sweep.evaluate` / :func:`labriform.sweep.evaluate_points` call this module
when ``engine="fast"`` (the default): :func:`supports` says whether it covers a case and
:func:`evaluate_points` returns the experiment's metrics for a column-wise list of designs.
The compiled kernels live in the package's small modules (numba, ``cache=True``), below.

What it computes, and how:

* **anchored flow, reset stopper** (the paper's model, the default): the fin loads are an
  exactly periodic function of time; one fin cycle is integrated per design and the body is
  advanced over that forcing table — its periodic orbit found by Newton's method on the cycle
  map when the 30-s transient from rest has provably died by the metric window, and the
  reference protocol integrated cycle by cycle over the table when it has not (turning and the
  contact stopper: only until the linearised cycle map predicts the state at the window start to
  1e-9 of the steady state, where the map is smooth around the orbit -- the *extrapolated
  transient* of :mod:`.periodic`; ``O_METHOD = METHOD_REPLAY`` replays every transient in
  full, the twin the tests compare with, and every map replays a sample of its extrapolated
  designs in full, :func:`check_transients`);
* **contact stopper, anchored flow**: the fin never depends on the body, so it is marched
  from rest (with the body) one cycle at a time until its state at a cycle start repeats, or
  it is held on the same stop at the power stroke's end of two successive cycles -- its own
  periodic orbit, of the fin-beat period, the one a march from rest reaches (:mod:`.orbit`); that cycle is then the forcing table and the body is driven over it as
  above. Where the fin does not repeat its cycle in time (subharmonic, quasi-periodic or slow
  fins) the whole protocol is marched; every map checks a sample against the march
  (:func:`check_orbits`);
* **an ambient current** (DESIGN §7 item 5: it breaks the straight-line symmetry the
  shortcuts use): marched, as below, with the body's momenta relative to the water;
* **relative flow, forward run, reset stopper, still water**: the fins see the body's motion,
  but at each reset the whole state is the body's surge momentum (the fins mirror each other),
  so the protocol is the iteration of one smooth scalar cycle map (:mod:`.coupled`): a handful
  of exact coupled cycles (the fixed point by the secant, the orbit from rest), interpolants
  through them, and the protocol's ~K + N iterations on the interpolants -- accepted where two
  successive interpolants give the same window to 1e-6, marched where not; every map marches
  a sample (:func:`check_sections`);
* **relative flow** otherwise (turning, the contact stopper), or a fin not on its orbit: fins
  and body are marched together through the whole protocol (rest at t = 0, window
  ``[ceil(30 s / T0) T0, + 10 T0]``) with the same fixed-step exponential integrator and event
  handling.

*The rigid fin's options* (issue 10, DESIGN §7 items 1-3) run on every path above: any
planform (the per-design blade-element table of :func:`.loads.quad_nodes_fin`, the power
stroke's closed form :func:`labriform.planform.locked_terms_of`, the inertial load at the area
centroid, ``m_p, I_p`` from an areal density; ``C_root``, ``C_tip``, ``areal_density`` are design
columns, a ``table`` planform is fixed per map), ``fin_inertia = "full"`` (the servo axis's
moments about m, :func:`.loads.axis_moment`, a forcing beside the exponential integrator's
unchanged linear part) and ``fin_added_mass = "strip"`` (the water's Lagrange terms in the
feathering equation and its momentum folded into the body's momentum variables,
:func:`.loads.strip_momentum`, so its jumps at resets and impacts are impulses on the body);
the fin columns come from :mod:`labriform.planform` (:mod:`.finrow`); under ``body_moment =
"full"`` the full inertia's plate also spins about its centre (:func:`.loads.plate_spin`).
The paper's fin takes
exactly the paper's branches (bitwise). The segmented fin (``fin_segments >= 1``, item 4) has its
own driver, :mod:`.flexfin` (:mod:`.dispatch` routes): the anchored flow with both stoppers, an
upper feathering stop, an ambient current and the strip water, and the relative flow in every
experiment (in a turn or a current both fins' chains marched with the planar body,
:mod:`.chainpair`). Agreement with the
reference path on these options (``tests/engine/test_fast_fin_reference.py``): ~1e-7 .. 1e-5 on
forward and anchored runs, up to ~2e-4 on turning and contact-stopper runs, within the
tolerances above.

Every design is evaluated independently and deterministically, so results are bitwise the same
whatever the batch size, the chunking or the number of threads.

Agreement with the reference path (``tests/engine/test_fast_engine.py``): speed and Strouhal number
within ~1e-5 relative on typical designs (2e-4 at worst, on designs with almost no net
thrust), efficiencies within ~1e-4, max feathering within 1e-4 deg, turning radius and period
within ~1e-4; the stated tolerances are 0.2 %, 0.5 %, 0.2 deg and 0.5 %. The ``aoa="signed"``
reading cannot be checked against the reference at present: the reference integration stalls
on a roundoff-level sign of ``v.m`` on the stopper (see :mod:`.loads`).

Cost (``benchmarks/bench_engine.py``, 2 cores): ~0.3 ms for one design after warm-up, ~70 us
per design in a 10^4-design map, ~3 ms per design marched (contact stopper off its orbit,
relative-flow turning), ~0.8 ms by the relative flow's section map.
The first call compiles the kernels (~25 s) into numba's on-disk cache; later processes load
them in ~0.2 s.

Modules (each one concern)
--------------------------
:mod:`.table`
    the Python API: designs -> parameter table -> kernels -> metrics.
:mod:`.coupled`
    the relative flow's forward run as the body's one-dimensional section map.
:mod:`.finrow`
    the fin columns of the design rows (planform, masses, servo-axis and strip-water terms)
    from :mod:`labriform.planform`.
:mod:`.layout`
    indices of the parameter row, option vector, output row, forcing channels, body state and
    the named offsets of the per-design scratch.
:mod:`.jit`
    compiled twins of the physics layer's scalar functions (servo, fin frame, eq 12, the power
    stroke's closed form, quadrature mapping, hold test, body loads and eqs 23-31).
:mod:`.etd`
    the exponential integrator's coefficients (ETDRK4 for the feathering joint).
:mod:`.loads`
    one stage: blade-element sums, the fins' momenta, stop moments.
:mod:`.events`
    Hermite event location, the largest feathering angle, lift-off.
:mod:`.step`
    one ETDRK4/RK4 step with events; the momentum-form body rhs; the stroke schedule.
:mod:`.periodic`
    the forcing table and the Newton periodic shortcut.
:mod:`.march`
    fins and body marched together through the protocol.
:mod:`.drivers`
    ``run_design``, ``run_serial`` (a batch; without the GIL, so a large one runs on several
    threads, :func:`.table.run_table`).
:mod:`.stepping`
    the closed-loop simulation of :mod:`labriform.control`: any number of fish advanced by a
    control period, each fin on its own commanded servo schedule (:mod:`labriform.servo`).
"""

from __future__ import annotations

from .dispatch import evaluate_points, supports
from .table import (CHUNK, SERIAL_MAX, STEP_SETTINGS, check_orbits, check_sections,
                    check_transients, design_status, design_table, metrics_from_raw, run_table, warmup)

__all__ = ["supports", "evaluate_points", "design_table", "run_table", "metrics_from_raw",
           "design_status", "check_orbits", "check_transients", "check_sections", "warmup", "STEP_SETTINGS",
           "CHUNK", "SERIAL_MAX"]
