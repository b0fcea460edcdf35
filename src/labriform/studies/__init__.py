"""The paper's studies (Behbahani & Tan 2016, sections 4–6) as functions.

Each study evaluates the model through :func:`labriform.evaluate` (the fast engine) and returns
a :class:`StudyResult` — a labelled Dataset, a figure and a caption:

=========================  =======================================================
:func:`fig08`              rigid joint P/R = 1..5 vs. flexible JF1 (section 4.3)
:func:`fig09`              anchored body: max feathering angle vs. frequency
:func:`fig10`..`fig12`     JF1 forward speed, turning period, turning radius
:func:`fig13`, `fig14`     JF1–JF3 and JF1 vs. JF4 speed vs. frequency (section 5)
:func:`fig15`, `fig16`     mechanical efficiency; efficiency over frequency x K_S (section 6)
:func:`table2`             efficiency and Strouhal number of JF1–JF3
:func:`options_study`      what the stopper and flow readings change
:func:`design_study`       the design question: speed–efficiency Pareto fronts
=========================  =======================================================

:func:`run_all` runs them all and checks the paper's findings (:mod:`.findings`: each figure's
checks sit beside its study); :func:`write_outputs` writes the figures and data, and
:func:`labriform.report.write_report` the HTML report. Grid sizes come from a
:class:`Resolution`: :data:`FULL` or the coarse :data:`QUICK`.
"""

from .common import FULL, QUICK, RESOLUTIONS, Resolution, StudyResult, forward_by_joint
from .design import design_study
from .efficiency import fig15, fig16, table2
from .checks import Claim
from .findings import CLAIMS, Finding, evaluate_findings
from .joints import fig13, fig14
from .options import options_study
from .reproduce import Outputs, ReproduceRun, ResultWriter, run_all, write_outputs
from .rigid import fig08
from .validation import fig09, fig10, fig11, fig12, turn_sweep

__all__ = ["FULL", "QUICK", "RESOLUTIONS", "Resolution", "StudyResult", "forward_by_joint",
           "fig08", "fig09", "fig10", "fig11", "fig12", "fig13", "fig14", "fig15", "fig16",
           "table2", "options_study", "design_study", "turn_sweep", "Finding", "Claim", "CLAIMS",
           "evaluate_findings", "ReproduceRun", "Outputs", "ResultWriter", "run_all",
           "write_outputs"]
