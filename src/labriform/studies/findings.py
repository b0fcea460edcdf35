"""The paper's qualitative findings (sections 4.3–6), each checked against the study data.

Every finding is a statement of the paper, a programmatic check on the model's study data, what
the model gives (with numbers), the verdict — reproduced or not — and, where it is not, the
physical reason in the model. The checks compare curves; they never adjust the model
(DESIGN §3 item 11). A check whose study is missing, or whose grid is too coarse to decide,
is reported as not evaluated.

The reasons are derived from quantities in the study data (speeds, feathering angles,
efficiencies, Strouhal numbers), stated for the options the studies ran with.

Each check lives beside the study that makes its data, as a :class:`~.checks.Claim` in that
module's ``CLAIMS`` (fig 8 in :mod:`.rigid`, figs 9–12 in :mod:`.validation`, 13–14 in
:mod:`.joints`, 15–16 and Table 2 in :mod:`.efficiency`); :data:`CLAIMS` here is the registry,
in the report's order, and the functions below evaluate it. The design study's statements about
the optimal joint (:mod:`.design`) are a registry of their own, :data:`DESIGN_CLAIMS`: they answer
the paper's design question rather than reproduce a finding, and are not counted with these.
"""

from __future__ import annotations

import xarray as xr

from . import design_checks, efficiency, joints, rigid, validation
from .checks import STATUS, Claim, Finding, Results
from .options import option_findings

__all__ = ["Finding", "Claim", "STATUS", "CLAIMS", "JOINT_CLAIMS", "DESIGN_CLAIMS", "ORDER",
           "evaluate_findings", "evaluate_joint_findings", "evaluate_option_findings",
           "evaluate_design_findings"]

#: every finding of the paper that the model is checked against, in the report's order
CLAIMS: tuple[Claim, ...] = (*rigid.CLAIMS, *validation.CLAIMS, *joints.CLAIMS,
                             *efficiency.CLAIMS)
#: the joint findings of figs 13 and 15: their checks read one ``(joint, freq)`` Dataset, so they
#: are also evaluated under each model-option set
JOINT_CLAIMS: tuple[Claim, ...] = tuple(c for c in CLAIMS if c.on_dataset)
#: the keys of :data:`CLAIMS`, in order
ORDER: tuple[str, ...] = tuple(c.key for c in CLAIMS)
#: what the design study's Pareto fronts say about the optimal joint (:mod:`.design`): the
#: paper's design question answered, kept apart from the findings the model reproduces or not
DESIGN_CLAIMS: tuple[Claim, ...] = tuple(design_checks.CLAIMS)


def evaluate_findings(results: Results) -> list[Finding]:
    """Every finding of :data:`CLAIMS` on the study results, in order.

    ``results`` maps study keys (``"fig08"``, ..., ``"table2"``) to :class:`StudyResult`;
    a finding whose study is missing is returned as not evaluated.
    """
    return [c.evaluate(results) for c in CLAIMS]


def evaluate_joint_findings(ds: xr.Dataset, source_key: str | None = None) -> list[Finding]:
    """The joint-comparison findings (:data:`JOINT_CLAIMS`) on one ``(joint, freq)`` forward
    Dataset; ``source_key`` replaces each finding's source when given."""
    return [c.evaluate_dataset(ds, source_key) for c in JOINT_CLAIMS]


def evaluate_option_findings(results: Results) -> dict[str, list[Finding]]:
    """Option-set label -> the joint findings on that set's data of the option study
    (empty when the option study was not run)."""
    if "options" not in results:
        return {}
    return option_findings(results["options"], JOINT_CLAIMS)


def evaluate_design_findings(results: Results) -> list[Finding]:
    """The design findings (:data:`DESIGN_CLAIMS`) on the design study; empty when it was not
    run."""
    if "design" not in results:
        return []
    return [c.evaluate(results) for c in DESIGN_CLAIMS]
