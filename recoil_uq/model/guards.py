"""What :func:`recoil_uq.simulate` checks before any work: the range policy of the factor
table and the size of the call (runs, steps, memory) against the work caps.

Ranges (:class:`~recoil_uq.model.factors.Physical`, one policy for every entry point)
--------------------------------------------------------------------------------------
- above a factor's physical ceiling (a 100 km water depth, a 533.4 m riser: a unit slip or a
  typo): wrong input, refused for the whole call before any work, in one line naming the
  factor, the value, the physical range and the unit it looks like
  (:func:`~recoil_uq.model.factors.refuse_unphysical`);
- below its floor, or an impossible combination (a wall that leaves no bore around the drill
  pipe): a physically impossible *sample*, flagged per sample in ``status`` and solved no
  further (:func:`~recoil_uq.model.factors.physical_violations`); the others are solved;
- physical but outside the study range of model-spec §7: solved, and said once per call, one
  warning line on the ``recoil_uq.model`` logger
  (:func:`~recoil_uq.model.factors.study_range_note`).

Study files are stricter: their values must lie in the study range (docs/studies.md).

Work caps
---------
A call (or a study, :func:`recoil_uq.study.plan.build_design`) above a cap is refused in one
line with its estimate and the way to force it, before anything is built. The caps are
generous: nothing shipped or tested comes near them.

========================  ===============================================================
:data:`MAX_RUNS`          10 000 000 runs (samples of one call, runs of one design)
:data:`MAX_STEPS_PER_RUN` 10 000 000 steps of one run (:func:`integration_steps`)
:data:`MAX_WORK`          10¹² sample-steps (runs × steps per run)
:data:`MAX_MEMORY`        16 GiB estimated: the samples, the outputs and the time series
========================  ===============================================================

Forcing: ``recoil-uq simulate --force``, ``recoil-uq run --force`` or ``[study] force =
true``; in Python, ``with recoil_uq.force(): recoil_uq.simulate(...)`` (``simulate`` takes
no ``force`` keyword: its keywords are the solver options, stored with the results) or
``run_study(..., force=True)``.
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.dataset import SERIES
from recoil_uq.model.factors import refuse_unphysical, study_range_note
from recoil_uq.model.metrics import metrics_of
from recoil_uq.model.options import DEFAULT_RECOIL_WINDOW, DEFAULT_TOLERANCE, ResolvedOptions
from recoil_uq.model.params import RecoilParameters

__all__ = [
    "MAX_RUNS",
    "MAX_STEPS_PER_RUN",
    "MAX_WORK",
    "MAX_MEMORY",
    "WorkEstimate",
    "WorkLimitError",
    "estimate_call",
    "integration_steps",
    "bytes_per_run",
    "before_solve",
    "force",
    "forced",
    "within_study",
    "logger",
]

#: Most runs of one call or one design.
MAX_RUNS = 10_000_000
#: Most steps of one run.
MAX_STEPS_PER_RUN = 10_000_000
#: Integration steps per simulated second, an upper estimate (:func:`integration_steps`).
STEPS_PER_SECOND = 50
#: Most sample-steps (runs × steps per run) of one call or one study.
MAX_WORK = 10**12
#: Most memory [bytes] a call or a study is estimated to hold.
MAX_MEMORY = 16 * 2**30

#: The logger of the model's notes (a value outside the study range).
logger = logging.getLogger("recoil_uq.model")

_FORCED: contextvars.ContextVar[bool] = contextvars.ContextVar("recoil_uq_forced", default=False)
_QUIET: contextvars.ContextVar[bool] = contextvars.ContextVar("recoil_uq_quiet", default=False)

#: Floats per run besides the time series: the factors, the outputs, the solver's state.
_FLOATS_PER_RUN = 256


class WorkLimitError(ModelError):
    """A call or a study above a work cap (refused before any work)."""


@dataclass(frozen=True)
class WorkEstimate:
    """The size of a call or a study, estimated before anything is built.

    Attributes
    ----------
    runs : int
        Model runs (samples).
    steps_per_run : int
        Integration steps of one run (:func:`integration_steps`).
    memory : float
        Bytes held at once (the samples, the outputs, the time series).
    """

    runs: int
    steps_per_run: int
    memory: float

    @property
    def work(self) -> int:
        """Sample-steps: runs × steps per run."""
        return self.runs * self.steps_per_run

    def excess(self) -> list[str]:
        """What lies above its cap, each as ``"<estimate> (cap <cap>)"``; empty when none."""
        found = []
        if self.runs > MAX_RUNS:
            found.append(f"{_count(self.runs)} runs (cap {_count(MAX_RUNS)})")
        if self.steps_per_run > MAX_STEPS_PER_RUN:
            found.append(
                f"{_count(self.steps_per_run)} steps per run (cap {_count(MAX_STEPS_PER_RUN)})"
            )
        if self.work > MAX_WORK:
            found.append(f"{self.work:.3g} sample-steps (cap {MAX_WORK:.0e})")
        if self.memory > MAX_MEMORY:
            found.append(f"about {_size(self.memory)} of memory (cap {_size(MAX_MEMORY)})")
        return found

    def refuse(self, what: str, advice: str, how_to_force: str) -> None:
        """Raise :class:`WorkLimitError` when a cap is exceeded: one line, ``what`` first."""
        excess = self.excess()
        if excess:
            raise WorkLimitError(
                f"{what}: {'; '.join(excess)}: above the work caps; {advice}, or force it "
                f"({how_to_force})"
            )


def _count(n: float) -> str:
    return f"{int(n):,}" if n < 1e15 else f"{n:.3g}"


def _size(nbytes: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes / 2**10:.3g} KiB"


def integration_steps(options: ResolvedOptions) -> int:
    """Steps of one run, estimated from above: the compiled kernel takes its own steps per
    sample, about :data:`STEPS_PER_SECOND` per simulated second at the default tolerance (10
    to 20 measured over the factor ranges) and ``(tolerance₀/tolerance)^(1/8)`` times that at
    another (its error falls as the step's 8th power). The time series' points, which follow
    ``time_step``, are counted in :func:`bytes_per_run`."""
    scale = (DEFAULT_TOLERANCE / options.tolerance) ** 0.125
    return int(math.ceil(options.duration * STEPS_PER_SECOND * scale))


def bytes_per_run(options: ResolvedOptions) -> float:
    """Memory one run holds [bytes]: its factors, outputs and solver state, its time series
    (``keep_time_series``: twice, while they are stacked) and heave components."""
    floats = _FLOATS_PER_RUN + len(metrics_of(options.formulation, options.criteria))
    if options.keep_time_series:
        values = sum(
            _series_width(dims)
            for _, (dims, _, _, scope) in SERIES.items()
            if scope == "both" or options.force_balance
        )
        floats += 2 * values * (options.steps + 1)
    if options.heave == "irregular":
        floats += 8 * int(options.wave_components)  # frequencies, amplitudes, phases, stages
    return 8.0 * floats


def _series_width(dims: tuple[str, ...]) -> int:
    """Values per time point of a time series: 3 blocks, 2 springs, else 1."""
    return {"block": 3, "spring": 2}.get(dims[1], 1) if len(dims) == 3 else 1


def estimate_call(n_samples: int, options: ResolvedOptions) -> WorkEstimate:
    """The work of a :func:`~recoil_uq.simulate` call of ``n_samples`` samples."""
    return WorkEstimate(n_samples, integration_steps(options), n_samples * bytes_per_run(options))


def before_solve(
    factors: Mapping[str, np.ndarray], options: ResolvedOptions, parameters: RecoilParameters
) -> None:
    """The checks of :func:`~recoil_uq.simulate` before any work (the module docstring):
    values above a physical ceiling refused, the note on values outside the study range, the
    work caps (unless :func:`forced`)."""
    refuse_unphysical(factors)
    n = len(next(iter(factors.values()))) if factors else 0
    if not forced():
        estimate_call(n, options).refuse(
            f"simulate ({_count(n)} run{'s' if n != 1 else ''} of {options.duration:g} s at "
            f"time_step {options.time_step:g} s)",
            "give fewer samples per call, a larger time_step (the series) or tolerance, or a "
            "shorter duration",
            "recoil-uq simulate --force; in Python: with recoil_uq.force(): simulate(...)",
        )
    if not _QUIET.get():
        note = study_range_note(factors, parameters)
        if note is not None:
            logger.warning("simulate: %s", note)
        window = options.recoil_window
        rig = options.force_balance and options.criteria == "rig"
        if rig and window == options.duration < DEFAULT_RECOIL_WINDOW:
            logger.warning(  # the default window, cut to a short run (R4.1)
                "simulate: the rig's checks read a recoil window of only %g s, the duration: "
                "give duration >= %g s for the rig's verdict",
                window,
                DEFAULT_RECOIL_WINDOW,
            )


@contextlib.contextmanager
def force() -> Iterator[None]:
    """Inside the block, :func:`~recoil_uq.simulate` runs past the work caps."""
    token = _FORCED.set(True)
    try:
        yield
    finally:
        _FORCED.reset(token)


def forced() -> bool:
    """True inside :func:`force`."""
    return _FORCED.get()


def within_study(function: Callable, samples, /, *, force: bool = False, **options):
    """``function(samples, **options)`` as a chunk of a study (``function`` is ``simulate``):
    the study was checked as a whole before its first chunk, so the call runs past the work
    caps when the study was forced, and the values outside the study range that a
    distribution's tail gives are not said again for every chunk (the study says it once)."""
    quiet = _QUIET.set(True)
    forcing = _FORCED.set(bool(force) or _FORCED.get())
    try:
        return function(samples, **options)
    finally:
        _FORCED.reset(forcing)
        _QUIET.reset(quiet)
