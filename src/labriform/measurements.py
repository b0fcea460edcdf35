"""Tank measurements for identification: a tidy CSV, one measurement per row, validated on load.

File format (DESIGN §5; paper section 4.1–4.2)::

    # comment lines start with '#'; blank lines are skipped
    experiment,joint,freq_hz,amplitude_deg,pr,quantity,value,std
    forward,JF1,1.0,25,1,speed_m_s,0.0074,0.0004
    turning,rigid,1.111,25,2,turning_period_s,27.7,
    anchored,JF1,1.5,25,1,max_feathering_deg,41.0,2.5

``experiment``
    ``forward`` | ``turning`` | ``anchored`` (paper section 4.1, DESIGN §3 item 15).
``joint``
    a name: a preset (``JF1``..``JF4``, ``rigid``) or the user's own label. A fit uses the rows
    of one joint (``labriform identify --joint``).
``freq_hz``, ``amplitude_deg``, ``pr``
    the gait: effective fin-beat frequency [Hz] (> 0), servo amplitude gamma_A [deg] in
    (0, 90), power/recovery stroke speed ratio P/R (> 0).
``quantity``
    what was measured, in the unit its name carries (SI, except degrees):

    ==========  =====================================================================
    forward     ``speed_m_s`` (signed), ``max_feathering_deg``
    turning     ``turning_radius_m`` (> 0), ``turning_period_s`` (> 0), ``max_feathering_deg``
    anchored    ``max_feathering_deg`` (>= 0), ``mean_thrust_n``
    ==========  =====================================================================
``value``
    the measurement (e.g. the mean of the paper's 10 repeats), a finite number.
``std``
    optional (the column may be absent and any cell empty): the measurement's standard
    deviation, in the unit of ``value``, > 0. The fit weights each row by ``1/std``.

Columns may come in any order; a column not named above is an error (a misspelt ``std``
column must not silently drop the weights). Every problem in the file is reported at once,
each with its row (the line number in the file, counting comment lines) and column.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from .designspace import experiment
from .params import ParameterError

__all__ = ["COLUMNS", "REQUIRED_COLUMNS", "QUANTITIES", "SWEEP_EXPERIMENT", "Measurement",
           "MeasurementSet", "MeasurementError", "load_measurements", "parse_measurements",
           "format_measurements", "write_measurements", "bundled_path"]

#: columns of a measurement file, in their canonical order
COLUMNS = ("experiment", "joint", "freq_hz", "amplitude_deg", "pr", "quantity", "value", "std")
#: columns every file must have (``std`` is optional)
REQUIRED_COLUMNS = COLUMNS[:-1]
#: the quantities each experiment can measure (a subset of its metrics in
#: :data:`labriform.designspace.METRICS`: those a tank trial can record)
QUANTITIES: dict[str, tuple[str, ...]] = {
    "forward": ("speed_m_s", "max_feathering_deg"),
    "turning": ("turning_radius_m", "turning_period_s", "max_feathering_deg"),
    "anchored": ("max_feathering_deg", "mean_thrust_n"),
}
#: the experiment name in a measurement file -> its canonical name in the registry
#: (:data:`labriform.designspace.EXPERIMENTS`), which the sweeps and engines use
SWEEP_EXPERIMENT = {name: experiment(name).name for name in QUANTITIES}
#: quantities that are positive (> 0) or non-negative (>= 0) by definition
_POSITIVE = {"turning_radius_m", "turning_period_s"}
_NON_NEGATIVE = {"max_feathering_deg"}
#: the largest measurement file read (bytes): ~2 million rows; bounds memory
MAX_FILE_BYTES = 256 * 2**20
#: how many problems a MeasurementError message lists before it says "... and N more"
_MAX_LISTED = 25


class MeasurementError(ParameterError):
    """A measurement file with problems; ``problems`` lists each with its row and column.

    The message is one line: a summary, then the problems joined with ``'; '``.
    """

    def __init__(self, source: str, problems: Sequence[str]):
        self.source = source
        self.problems = list(problems)
        n = len(self.problems)
        shown = self.problems[:_MAX_LISTED]
        more = f"; ... and {n - len(shown)} more" if n > len(shown) else ""
        super().__init__(f"{source}: {n} problem{'s' if n != 1 else ''}: "
                         + "; ".join(shown) + more)


@dataclass(frozen=True)
class Measurement:
    """One row of a measurement file (units as the column names say; ``std`` NaN if not given).

    ``row`` is the line number in the source file (0 for measurements built in code).
    """

    experiment: str
    joint: str
    freq_hz: float
    amplitude_deg: float
    pr: float
    quantity: str
    value: float
    std: float = math.nan
    row: int = 0

    def __post_init__(self) -> None:
        for name in ("freq_hz", "amplitude_deg", "pr", "value", "std"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "row", int(self.row))

    @property
    def has_std(self) -> bool:
        return math.isfinite(self.std)

    @property
    def sweep_experiment(self) -> str:
        """The experiment name :func:`labriform.sweep.evaluate_points` uses."""
        return SWEEP_EXPERIMENT[self.experiment]

    @property
    def condition(self) -> tuple[str, str, float, float, float]:
        """What the model has to run for this row: ``(experiment, joint, freq, amplitude, pr)``."""
        return (self.experiment, self.joint, self.freq_hz, self.amplitude_deg, self.pr)

    def label(self) -> str:
        """A short human-readable label, e.g. ``forward JF1 1.5 Hz 25 deg P/R 1 speed_m_s``."""
        return (f"{self.experiment} {self.joint} {self.freq_hz:g} Hz {self.amplitude_deg:g} deg "
                f"P/R {self.pr:g} {self.quantity}")


@dataclass(frozen=True)
class MeasurementSet(Sequence):
    """An ordered, immutable collection of measurements, with the file it came from."""

    items: tuple[Measurement, ...]
    source: str = "<measurements>"

    def __post_init__(self) -> None:
        object.__setattr__(self, "items", tuple(self.items))

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return MeasurementSet(self.items[i], self.source)
        return self.items[i]

    def __iter__(self) -> Iterator[Measurement]:
        return iter(self.items)

    @property
    def joints(self) -> tuple[str, ...]:
        """The joint names present, in order of first appearance."""
        return tuple(dict.fromkeys(m.joint for m in self.items))

    @property
    def values(self) -> np.ndarray:
        return np.array([m.value for m in self.items], dtype=float)

    @property
    def stds(self) -> np.ndarray:
        """Standard deviations (NaN where a row gives none)."""
        return np.array([m.std for m in self.items], dtype=float)

    def select(self, *, joint: str | None = None, experiment: str | None = None,
               quantity: str | None = None) -> "MeasurementSet":
        """The rows matching every given field (joint names compare case-insensitively)."""
        def keep(m: Measurement) -> bool:
            return ((joint is None or m.joint.casefold() == joint.casefold())
                    and (experiment is None or m.experiment == experiment)
                    and (quantity is None or m.quantity == quantity))
        return MeasurementSet(tuple(m for m in self.items if keep(m)), self.source)

    def with_values(self, values: Iterable[float]) -> "MeasurementSet":
        """The same rows with new values (e.g. synthetic data); stds kept."""
        vals = list(values)
        if len(vals) != len(self.items):
            raise ParameterError(f"with_values: {len(vals)} values for {len(self.items)} rows")
        return MeasurementSet(tuple(_replace(m, value=float(v)) for m, v in zip(self.items, vals)),
                              self.source)

    def with_stds(self, stds: Iterable[float]) -> "MeasurementSet":
        """The same rows with new standard deviations (NaN for none)."""
        s = list(stds)
        if len(s) != len(self.items):
            raise ParameterError(f"with_stds: {len(s)} stds for {len(self.items)} rows")
        return MeasurementSet(tuple(_replace(m, std=float(v)) for m, v in zip(self.items, s)),
                              self.source)

    def to_records(self) -> list[dict]:
        """One dict per row with the file's columns (``std`` None if not given)."""
        out = []
        for m in self.items:
            d = {k: v for k, v in asdict(m).items() if k in COLUMNS}
            d["std"] = m.std if m.has_std else None
            out.append(d)
        return out


def _replace(m: Measurement, **kw) -> Measurement:
    d = {f.name: getattr(m, f.name) for f in fields(m)}
    d.update(kw)
    return Measurement(**d)


def _number(text: str, where: str, problems: list[str], *, required: bool = True) -> float | None:
    t = text.strip()
    if t == "":
        if required:
            problems.append(f"{where}: empty, expected a number")
        return None
    try:
        v = float(t)
    except ValueError:
        problems.append(f"{where}: {t!r} is not a number")
        return None
    if not math.isfinite(v):
        problems.append(f"{where}: {t!r} is not finite")
        return None
    return v


def parse_measurements(text: str, source: str = "<measurements>") -> MeasurementSet:
    """Parse and validate measurement CSV text; raise :class:`MeasurementError` listing every
    problem (with row = line number and column), or return the :class:`MeasurementSet`."""
    problems: list[str] = []
    lines = text.splitlines()
    # (line number, text) of the lines that are neither blank nor comments
    content = [(i + 1, ln) for i, ln in enumerate(lines)
               if ln.strip() and not ln.lstrip().startswith("#")]
    if not content:
        raise MeasurementError(source, ["no header row: expected the columns "
                                        + ",".join(COLUMNS)])
    try:
        rows = list(csv.reader(io.StringIO("\n".join(ln for _, ln in content))))
    except csv.Error as e:  # a NUL byte, a field over the csv module's limit, ...
        raise MeasurementError(source, [f"not a CSV file: {e}"]) from None
    header_line = content[0][0]
    header = [h.strip() for h in rows[0]]
    col: dict[str, int] = {}
    for j, h in enumerate(header):
        if h in col:
            problems.append(f"row {header_line}: column {h!r} appears twice")
        elif h not in COLUMNS:
            problems.append(f"row {header_line}: unknown column {h!r} (valid columns: "
                            f"{', '.join(COLUMNS)})")
        else:
            col[h] = j
    for h in REQUIRED_COLUMNS:
        if h not in col:
            problems.append(f"row {header_line}: missing column {h!r}")
    if problems:  # rows cannot be read reliably without the right header
        raise MeasurementError(source, problems)
    items = []
    for (line, _), fields_ in zip(content[1:], rows[1:]):
        row_problems: list[str] = []
        if len(fields_) != len(header):
            problems.append(f"row {line}: {len(fields_)} fields, expected {len(header)} "
                            f"({','.join(header)})")
            continue
        cell = {h: fields_[j] for h, j in col.items()}
        where = {h: f"row {line}, column {h!r}" for h in COLUMNS}
        exp = cell["experiment"].strip()
        if exp not in QUANTITIES:
            row_problems.append(f"{where['experiment']}: unknown experiment {exp!r} (valid: "
                                f"{', '.join(QUANTITIES)})")
        joint = cell["joint"].strip()
        if not joint:
            row_problems.append(f"{where['joint']}: empty, expected a joint name")
        qty = cell["quantity"].strip()
        known = {q for qs in QUANTITIES.values() for q in qs}
        if qty not in known:
            row_problems.append(f"{where['quantity']}: unknown quantity {qty!r} (valid: "
                                f"{', '.join(sorted(known))})")
        elif exp in QUANTITIES and qty not in QUANTITIES[exp]:
            row_problems.append(f"{where['quantity']}: {qty!r} is not measured in a {exp!r} "
                                f"experiment (valid: {', '.join(QUANTITIES[exp])})")
        f = _number(cell["freq_hz"], where["freq_hz"], row_problems)
        if f is not None and f <= 0:
            row_problems.append(f"{where['freq_hz']}: {f:g} is invalid: must be > 0 (Hz)")
        a = _number(cell["amplitude_deg"], where["amplitude_deg"], row_problems)
        if a is not None and not 0 < a < 90:
            row_problems.append(f"{where['amplitude_deg']}: {a:g} is invalid: must be in "
                                "(0, 90) (deg)")
        pr = _number(cell["pr"], where["pr"], row_problems)
        if pr is not None and pr <= 0:
            row_problems.append(f"{where['pr']}: {pr:g} is invalid: must be > 0")
        v = _number(cell["value"], where["value"], row_problems)
        if v is not None and qty in _POSITIVE and v <= 0:
            row_problems.append(f"{where['value']}: {v:g} is invalid: a {qty} must be > 0")
        if v is not None and qty in _NON_NEGATIVE and v < 0:
            row_problems.append(f"{where['value']}: {v:g} is invalid: a {qty} must be >= 0")
        s = None
        if "std" in cell:
            s = _number(cell["std"], where["std"], row_problems, required=False)
            if s is not None and s < 0:
                row_problems.append(f"{where['std']}: {s:g} is invalid: a standard deviation "
                                    "must be > 0 (leave it empty if unknown)")
                s = None
            elif s is not None and s == 0:
                row_problems.append(f"{where['std']}: 0 is invalid: a standard deviation must "
                                    "be > 0 (leave it empty if unknown)")
                s = None
        if row_problems:
            problems += row_problems
            continue
        items.append(Measurement(exp, joint, f, a, pr, qty, v,
                                 math.nan if s is None else s, line))
    if not problems and not items:
        problems.append(f"no measurements after the header (row {header_line})")
    if problems:
        raise MeasurementError(source, problems)
    return MeasurementSet(tuple(items), source)


def load_measurements(path: str | Path) -> MeasurementSet:
    """Read and validate a measurement CSV file (see the module docstring for the format).

    Raises :class:`MeasurementError` (a :class:`~labriform.params.ParameterError`) listing every
    problem with its row and column, or ParameterError if the file cannot be read.
    """
    path = Path(path)
    try:
        if path.exists() and not path.is_file():
            raise ParameterError(f"measurement file {str(path)!r} is not a regular file")
        if path.exists() and path.stat().st_size > MAX_FILE_BYTES:
            raise ParameterError(f"measurement file {str(path)!r} is "
                                 f"{path.stat().st_size / 2**20:.0f} MiB: larger than the "
                                 f"{MAX_FILE_BYTES / 2**20:g} MiB limit")
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ParameterError(f"measurement file {str(path)!r} not found") from None
    except UnicodeDecodeError as e:
        raise ParameterError(f"measurement file {str(path)!r} is not UTF-8 text (byte at "
                             f"offset {e.start})") from None
    except OSError as e:
        raise ParameterError(f"measurement file {str(path)!r} cannot be read: "
                             f"{e.strerror or e}") from None
    return parse_measurements(text, source=str(path))


def format_measurements(data: Iterable[Measurement], header: str = "") -> str:
    """CSV text of ``data`` (with ``header`` as ``#`` comment lines) that
    :func:`parse_measurements` reads back exactly (floats written with ``repr``)."""
    buf = io.StringIO()
    for line in header.splitlines():
        buf.write(f"# {line}\n" if line else "#\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for m in data:
        w.writerow([m.experiment, m.joint, repr(m.freq_hz), repr(m.amplitude_deg), repr(m.pr),
                    m.quantity, repr(m.value), repr(m.std) if m.has_std else ""])
    return buf.getvalue()


def write_measurements(path: str | Path, data: Iterable[Measurement], header: str = "") -> Path:
    """Write :func:`format_measurements` to ``path``."""
    path = Path(path)
    path.write_text(format_measurements(data, header))
    return path


def bundled_path(name: str = "paper_synthetic.csv") -> Path:
    """Path of a data file shipped with labriform (``labriform/data/``), e.g. the synthetic
    identification data set made by ``examples/make_synthetic_data.py``."""
    from importlib import resources
    path = Path(str(resources.files("labriform") / "data" / name))
    if not path.is_file():
        raise ParameterError(f"bundled data file {name!r} not found in {path.parent}")
    return path
