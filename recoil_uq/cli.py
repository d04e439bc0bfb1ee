"""Command line: ``recoil-uq <command> ...`` (argparse only; the work is in the library).

Each command is a pair of small functions: ``_add_<command>(parser)`` declares its
arguments and sets ``handler``; ``_<command>(args) -> int`` calls the library. Add a command
by writing the pair and listing its name, one-line help and adder in :data:`_COMMANDS`. A
command's arguments are declared only when it runs or its help is shown (:class:`_Command`),
and the public face loads its names on first use, so ``recoil-uq --version`` and
``recoil-uq --help`` import neither numpy nor the model.

``-q`` / ``--quiet``: only errors on stderr (no warnings, notes or progress bar); ``-v`` /
``--verbose``: also the informational lines of the ``recoil_uq`` loggers (``-vv``: debug).
Both are taken before or after the command's name.

Bad input (a study file, an option, an output directory that belongs to another study) gives
one line ``recoil-uq: error: <file>: <key>: <value>: ... allowed ...`` on stderr and exit
code 2, before any work starts. Other exceptions are bugs and keep their traceback.

SIGINT (Ctrl-C) and SIGTERM (what ``timeout``, systemd, Slurm and ``docker stop`` send) end a
command the same way: the work is unwound (parallel workers stopped, finished chunks kept),
one line on stderr with the resume hint, exit code 130 or 143 (128 + the signal number).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import recoil_uq as rq

__all__ = ["main", "build_parser"]

PROG = "recoil-uq"
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE  # 141, as a shell reports a writer killed by SIGPIPE


class _Terminated(KeyboardInterrupt):
    """SIGTERM arrived: unwound like Ctrl-C (joblib stops its workers on KeyboardInterrupt)."""


def _raise_terminated(signum, frame) -> None:
    raise _Terminated


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises :class:`_Terminated` in the main thread while the command runs; the
    previous handler is restored afterwards (``main`` may be called from a program)."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be set from the main thread
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class _UsageError(Exception):
    """argparse found bad command-line syntax (the message is ready to print)."""


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message: str):  # one line instead of argparse's usage + message
        raise _UsageError(f"{PROG}: error: {message} (see '{self.prog} --help')")


class _Command(_ArgumentParser):
    """The parser of one command, whose arguments its adder declares on first use: when the
    command is parsed or its help shown, not when ``recoil-uq --help`` lists the commands."""

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.adder: Callable[[argparse.ArgumentParser], None] | None = None

    def _declare(self) -> None:
        adder, self.adder = self.adder, None
        if adder is not None:
            adder(self)
            _add_verbosity(self, argparse.SUPPRESS)

    def parse_known_args(self, args=None, namespace=None):
        self._declare()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self._declare()
        return super().format_help()

    def format_usage(self) -> str:
        self._declare()
        return super().format_usage()


def _add_verbosity(parser: argparse.ArgumentParser, default: Any) -> None:
    """``-q`` and ``-v``; a command's own take ``argparse.SUPPRESS`` as default, so that
    those given before the command's name stay."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        default=default,
        help="only errors on stderr: no warnings, notes or progress bar",
    )
    group.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=default,
        help="also the informational lines (-vv: debug lines) on stderr",
    )


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: an integer >= 1")
    return value


def _jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value == 0:
        raise argparse.ArgumentTypeError(
            f"{text!r}: allowed: a non-zero integer (1: serial, -1: all cores, -2: all but one)"
        )
    return value


# --- simulate -------------------------------------------------------------------------------


def _add_simulate(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.description = """\
Solve one emergency-disconnection case (by default the base case of Wang & Gao 2019: 3000 m,
21 in riser, heave 4.42 m at pi/10 rad/s, phase 0) and print its verdict and metrics: the
status first, then whether the clearance fell below the collision margin (and, with the force
balance, whether every acceptance check passed), then the factors and every output with its
unit. --json prints the same as one JSON object. With --png, also write the time history
of the run (model-spec-rig R7) as PNG: seven panels sharing time, (1) heave, (2) stroke with
its limits, the settled stroke and the top-out arrival, (3) tensioner force, total and per
unit, with the rig's ratings, (4) the anti-recoil valve and the tensioner mode, (5) LMRP
clearance with its margin, (6) LMRP and ring velocities, (7) effective tension; the recoil
window shaded, what follows the first stroke-limit arrival faded (not a result), and a
title (wrapped, never clipped) naming the case, the ARS setting and the failed checks; with
the force balance the line naming the file also names the governing check and its margin.
The panels a formulation does not compute say so (the paper's has no tensioner force,
valve or effective tension).

Factors not given stay at the base case. A value outside the study range but physical runs,
with one warning line; a value no riser or sea state can have (a depth <= 0 or above 12 km, a
riser diameter above 2 m: millimetres typed in metres) is refused in one line naming the
factor and its physical range, exit code 2 (docs/model.md, "Factor ranges"). A case above the
work caps (10 million integration steps) is refused unless --force."""
    factors = parser.add_argument_group("factors (model-spec §7; SI units, phase in degrees)")
    for name, factor in rq.FACTORS.items():
        factors.add_argument(
            f"--{name.replace('_', '-')}",
            type=float,
            metavar=factor.unit.upper(),
            help=f"{factor.long_name} [{factor.unit}], "
            f"study range {factor.range_text()}, physical "
            f"{factor.physical.text(factor.unit, rq.wang_gao_2019.seawater_density)}, "
            f"base {factor.base():g}",
        )
    solver = parser.add_argument_group("solver options")
    solver.add_argument(
        "--duration",
        type=float,
        default=_default("duration"),
        help=f"simulated time [s] (default {rq.DEFAULT_DURATION:g}, "
        f"{rq.DEFAULT_IRREGULAR_DURATION:g} with --heave irregular)",
    )
    solver.add_argument(
        "--time-step",
        type=float,
        default=_default("time_step"),
        help="spacing of the time series of --png [s] (default 0.05); the integration "
        "takes its own steps",
    )
    solver.add_argument(
        "--tolerance",
        type=float,
        default=_default("tolerance"),
        help=f"tolerance of the step control (default {rq.OPTION_RULES['tolerance'].default:g})",
    )
    solver.add_argument(
        "--dat-model",
        choices=_choices("dat_model"),
        default=_default("dat_model"),
        help="tensioner as the linear spring Kt or the gas-spring law "
        f"(default {_default('dat_model')})",
    )
    solver.add_argument("--no-drag", action="store_true", help="switch hydrodynamic drag off")
    solver.add_argument(
        "--mud-friction",
        choices=_choices("mud_friction"),
        default=_default("mud_friction"),
        help="annulus pressure drop as printed (A-2) or textbook Darcy "
        f"(default {_default('mud_friction')})",
    )
    solver.add_argument(
        "--mud-friction-sign",
        type=float,
        choices=(-1.0, 0.0, 1.0),
        default=_default("mud_friction_sign"),
        help="sign of the riser-wall mud friction (-1 down, 0 off, 1 up; "
        f"default {_default('mud_friction_sign'):g})",
    )
    solver.add_argument(
        "--frontal-force-sign",
        type=float,
        choices=(-1.0, 0.0, 1.0),
        default=_default("frontal_force_sign"),
        help=f"sign of the frontal mud force on the LMRP (default "
        f"{_default('frontal_force_sign'):g})",
    )
    solver.add_argument(
        "--collision-margin",
        type=float,
        default=_default("collision_margin"),
        help="collision when the minimum clearance is below this [m] "
        f"(default {_default('collision_margin'):g})",
    )
    solver.add_argument(
        "--heave",
        choices=_choices("heave"),
        default=_default("heave"),
        help="heave A sin(wt + phi), or a sea state from the sea-state factors "
        f"(docs/sea_states.md; default {_default('heave')})",
    )
    solver.add_argument(
        "--rao",
        default=_default("rao"),
        choices=tuple(rq.RAO_NAMES),
        help=f"heave RAO with --heave irregular (default {_default('rao')})",
    )
    solver.add_argument(
        "--formulation",
        choices=_choices("formulation"),
        default=_default("formulation"),
        help="the paper's model or the engineering force balance with its "
        f"acceptance checks (docs/engineering.md; default {_default('formulation')})",
    )
    solver.add_argument(
        "--inertia",
        choices=_choices("inertia"),
        default=_default("inertia"),
        help="block inertia (default: submerged for the paper, dry for force balance)",
    )
    solver.add_argument(
        "--anti-recoil", action="store_true", help="force balance: model the anti-recoil valve"
    )
    solver.add_argument(
        "--ars-direction",
        choices=_choices("ars_direction"),
        default=_default("ars_direction"),
        help="force balance: strokes the valve throttles "
        f"(default {rq.OPTION_RULES['ars_direction'].fallback})",
    )
    rig = parser.add_argument_group(
        "rig step (force balance; model-spec-rig, docs/engineering.md §7)"
    )
    rig.add_argument(
        "--ars-trigger",
        choices=_choices("ars_trigger"),
        default=_default("ars_trigger"),
        help="what arms the valve: the EDS signal after --ars-delay (may be negative), the "
        "stroke rate or the stroke reaching a level " + _fallback_text("ars_trigger"),
    )
    rig.add_argument(
        "--ars-end-state",
        choices=_choices("ars_end_state"),
        default=_default("ars_end_state"),
        help="what follows the throttle: nothing, APV isolation or the cylinder lock "
        + _fallback_text("ars_end_state"),
    )
    rig.add_argument(
        "--ars-end-delay",
        type=float,
        default=_default("ars_end_delay"),
        help="delay of the isolation or of the lock's arming after the closure [s] "
        + _fallback_text("ars_end_delay"),
    )
    rig.add_argument(
        "--units-lost-at-eds",
        type=int,
        default=_default("units_lost_at_eds"),
        help="tensioner units lost at the disconnection " + _fallback_text("units_lost_at_eds"),
    )
    rig.add_argument(
        "--recoil-window",
        type=float,
        default=_default("recoil_window"),
        help=f"recoil window of the rig's checks [s] (default {rq.DEFAULT_RECOIL_WINDOW:g}, or "
        "the duration if shorter)",
    )
    rig.add_argument(
        "--criteria",
        choices=_choices("criteria"),
        default=_default("criteria"),
        help="acceptance table: the rig's (default) or model-spec-engineering E8's",
    )
    parser.add_argument(
        "--png",
        metavar="PATH.png",
        type=_png_path,
        help="write the time history of the run here, as PNG (the name must end in .png): "
        "seven panels sharing time (heave, stroke, tensioner force, valve and mode, "
        "clearance, velocities, effective tension; model-spec-rig R7)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (status, verdict, factors and outputs with their units) "
        "instead of the text",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="solve a case above the work caps (steps per run, memory)",
    )
    parser.set_defaults(handler=_simulate)


def _png_path(text: str) -> str:
    """``--png``: a path ending in .png (the figure is written as PNG, whatever the name)."""
    if Path(text).suffix.lower() != ".png":
        raise argparse.ArgumentTypeError(
            f"{text!r}: the figure is written as PNG: give a path ending in .png"
        )
    return text


def _choices(option: str) -> tuple[str, ...]:
    """The values a choice option takes, from its one rule."""
    return rq.OPTION_RULES[option].choices


def _fallback_text(option: str) -> str:
    """``"(default eds)"``: what None means for an option, from its one rule."""
    fallback = rq.OPTION_RULES[option].fallback
    return (
        f"(default {fallback:g})" if isinstance(fallback, (int, float)) else f"(default {fallback})"
    )


def _default(option: str):
    """The default of an option, from its one rule (the SolverOptions field default)."""
    return rq.OPTION_RULES[option].default


def _simulate_options(args: argparse.Namespace) -> dict:
    """The solver options of ``recoil-uq simulate``: the flags ``--no-drag`` and
    ``--anti-recoil`` map onto ``drag`` and ``anti_recoil``, ``--png`` keeps the time series."""
    return dict(
        duration=args.duration,
        time_step=args.time_step,
        dat_model=args.dat_model,
        drag=not args.no_drag,
        mud_friction=args.mud_friction,
        mud_friction_sign=args.mud_friction_sign,
        frontal_force_sign=args.frontal_force_sign,
        collision_margin=args.collision_margin,
        keep_time_series=args.png is not None,
        heave=args.heave,
        rao=args.rao,
        formulation=args.formulation,
        inertia=args.inertia,
        anti_recoil=True if args.anti_recoil else None,
        ars_direction=args.ars_direction,
        tolerance=args.tolerance,
        ars_trigger=args.ars_trigger,
        ars_end_state=args.ars_end_state,
        ars_end_delay=args.ars_end_delay,
        units_lost_at_eds=args.units_lost_at_eds,
        recoil_window=args.recoil_window,
        criteria=args.criteria,
    )


def _simulate(args: argparse.Namespace) -> int:
    if args.png and not Path(args.png).resolve().parent.is_dir():  # before the solve
        raise rq.RecoilUQError(f"--png {args.png}: its folder does not exist")
    samples = {
        name: [getattr(args, name)] for name in rq.FACTORS if getattr(args, name) is not None
    }
    with rq.force() if args.force else contextlib.nullcontext():
        ds = rq.simulate(samples, **_simulate_options(args))
    case = ds.isel(sample=0)
    status = str(case.status.item())
    if status.startswith(_INVALID):  # one impossible case: bad input, nothing to show
        name = status.removeprefix(_INVALID).split(" ", 1)[0]
        given = f"{name} = {samples[name][0]:g}: " if name in samples else ""
        raise rq.ModelError(f"{given}{status}; nothing was solved")
    if args.png:
        drawn = _save_time_history(ds, args.png)
    if args.json:
        print(json.dumps(_case_record(case, args.png), indent=1, allow_nan=False))
    else:
        _print_case(case)
        if args.png:
            print(f"{args.png}: {drawn}")
    return 0 if status == "ok" else 1


def _save_time_history(ds, path: str) -> str:
    """Write the time history of the governing run of ``ds`` (the one run of ``simulate``)
    to ``path``; what it shows, in words."""
    governing = rq.governing_run(ds)
    position = governing.position if governing is not None else 0
    axes = rq.plot_time_history(ds, sample=position)
    rq.save_figure(axes[0].figure, path)
    words = f"time history of run {ds['sample'].values[position]} ({len(axes)} panels)"
    return f"{words}; {governing.describe()}" if governing is not None else words


#: The start of a status that says the sample could not exist (model/factors.py).
_INVALID = "invalid input: "
#: The outputs that make the verdict, shown first.
_VERDICT = ("status", "collision", "safe", "failed_checks")


def _verdict(case) -> dict[str, Any]:
    """The verdict of one solved case: in words, and its parts."""
    status = str(case.status.item())
    collision = bool(case["collision"].item())
    record: dict[str, Any] = {"status": status, "collision": collision}
    if "safe" in case.variables:
        record["safe"] = bool(case["safe"].item())
        failed = str(case["failed_checks"].item())
        record["failed_checks"] = [c for c in failed.replace(",", " ").split() if c]
    if status != "ok":
        words = "not solved"
    elif "safe" in record:
        words = "safe" if record["safe"] else "unsafe"
    else:
        words = "collision" if collision else "no collision"
    return {"verdict": words, **record}


def _plain(value: Any) -> Any:
    """A number or an array of a dataset as JSON (NaN: null)."""
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _case_record(case, png: str | None) -> dict[str, Any]:
    """``simulate --json``: the verdict, the factors and the outputs with their units."""
    record: dict[str, Any] = _verdict(case)
    record["collision_margin"] = float(case.attrs.get("collision_margin", 0.0))
    if "criteria" in case.attrs:  # the force balance's acceptance table (rig R1.5)
        record["criteria"] = case.attrs["criteria"]
    record["factors"] = {
        name: {
            "value": _plain(case[name].item()),
            "units": case[name].attrs.get("units", ""),
            "long_name": case[name].attrs.get("long_name", ""),
        }
        for name in rq.FACTORS
        if name in case.coords
    }
    record["outputs"] = {
        name: {
            "value": _plain(case[name].values.tolist()),
            "units": case[name].attrs.get("units", ""),
            "long_name": case[name].attrs.get("long_name", ""),
        }
        for name in rq.METRICS
        if name in case.variables and name not in _VERDICT
    }
    if png:
        record["figure"] = png
    record["recoil_uq_version"] = rq.__version__
    return record


def _print_case(case) -> None:
    """The text of ``simulate``: the verdict first, then the factors and the outputs."""
    verdict = _verdict(case)
    margin = float(case.attrs.get("collision_margin", 0.0))
    clearance = (
        f"min clearance {float(case['min_clearance'].item()):.6g} m; a collision is below "
        f"{margin:g} m"
    )
    print(f"status: {verdict['status']}")
    if "safe" in verdict:
        failed = ", ".join(verdict["failed_checks"]) or "none"
        print(f"verdict: {verdict['verdict']} (failed checks: {failed})")
        print(f"collision: {'yes' if verdict['collision'] else 'no'} ({clearance})")
    else:
        print(f"verdict: {verdict['verdict']} ({clearance})")
    print("factors:")
    for name in (name for name in rq.FACTORS if name in case.coords):
        print(f"  {name:24s} {case[name].item():12.6g} {case[name].attrs['units']}")
    print("outputs:")
    for name in (name for name in rq.METRICS if name in case.variables and name not in _VERDICT):
        values = case[name].values.reshape(-1)
        if values.dtype == bool or values.dtype.kind in "UO":
            text, units = ", ".join(str(v) if v != "" else "-" for v in values), ""
        else:
            text = ", ".join(f"{v:.6g}" for v in values)
            units = case[name].attrs.get("units", "")
        print(f"  {name:26s} {text} {units}  ({case[name].attrs['long_name']})")


# --- run ------------------------------------------------------------------------------------


def _add_run(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.description = """\
Run every model run of the study file STUDY.toml, then analyse the results.

Writes into DIR:
  DIR/chunks/chunk_NNNNNN.nc  results of each chunk of runs, written as each chunk finishes
  DIR/results.nc              all runs: factors, metrics, status, provenance (study text,
                              seed, solver options, recoil_uq version, creation time)
  DIR/indices.nc              the analysis: Sobol' or Morris indices, uncertainty
                              statistics, or the sweep / grid tables
  DIR/settings.nc             instead, for a settings study: P(unsafe) and margins per
                              condition and setting, the recommended settings
  DIR/study.toml              a copy of the study file, written before the first chunk

Resume: run the same command again after an interruption (Ctrl-C, SIGTERM, a crash, a
killed job). Chunks already in DIR/chunks are reused, the others are computed; the result
is the same as that of an uninterrupted run. Unreadable chunks are recomputed. A DIR
holding chunks or results of a different study, design, solver options or recoil_uq
version is refused unless --fresh is given. Until then 'analyze' and 'report' on DIR say
how far the run got. One run at a time: a second run on DIR is refused (DIR/.lock).

Everything is checked before any work starts; bad input leaves DIR untouched."""
    parser.add_argument("study", metavar="STUDY.toml", help="study file (see docs/studies.md)")
    parser.add_argument(
        "--out", metavar="DIR", required=True, help="output directory (created when missing)"
    )
    parser.add_argument(
        "--n-jobs",
        metavar="N",
        type=_jobs,
        default=1,
        help="worker processes as in joblib: 1 serial (default), -1 all cores, -2 all but one",
    )
    parser.add_argument(
        "--chunk-size",
        metavar="N",
        type=_positive_int,
        default=None,
        help="model runs per chunk (one solver call each); default: the "
        "study's chunk_size, or that of the chunks already in DIR",
    )
    parser.add_argument(
        "--fresh",
        action="store_true",
        help="discard the chunks already in DIR and start over (after the "
        "study file and options were checked)",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (it is shown only when stderr is a terminal)",
    )
    parser.add_argument(
        "--backend",
        choices=("loky", "dask"),
        default="loky",
        help="where the chunks run: loky, processes on this machine (default); "
        "dask, a dask.distributed cluster (pip install 'recoil_uq[dask]'; "
        "see docs/distributed.md). The results are the same bit for bit",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="with --backend dask: the address (tcp://host:8786) or scheduler "
        "file of a running dask scheduler; without it a local cluster of "
        "--n-jobs single-threaded worker processes is started for the run",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="run a study above the work caps (10 million runs, 10 million steps per run, "
        "10^12 sample-steps, 16 GiB; the study key [study] force = true does the same)",
    )
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    result = rq.run_study(
        args.study,
        args.out,
        n_jobs=args.n_jobs,
        chunk_size=args.chunk_size,
        fresh=args.fresh,
        progress=not (args.no_progress or args.quiet),
        backend=args.backend,
        scheduler=args.scheduler,
        force=args.force,
    )
    n = result.results.sizes["sample"]
    print(
        f"{result.results_path}: {n} runs ({int((result.results['status'] != 'ok').sum())} failed)"
    )
    _print_analysis(result)
    return 0


def _print_analysis(result) -> None:
    """The analysis files that run_study or analyze_dir wrote (``result``), and how an
    automatic stop ended."""
    print(f"{result.indices_path}: analysis")
    if "stop_message" in result.indices.attrs:
        print(f"  {result.indices.attrs['stop_message']}")
    for name, data in (
        (rq.CONVERGENCE_FILE, result.convergence),
        (rq.REGIONAL_FILE, result.regional),
    ):
        if data is not None:
            print(f"{result.out_dir / name}: {name.removesuffix('.nc')}")


# --- analyze --------------------------------------------------------------------------------


def _add_analyze(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.description = f"""\
Analyse DIR/{rq.RESULTS_FILE} of a finished 'recoil-uq run' again and rewrite DIR/{rq.INDICES_FILE}
(DIR/settings.nc for a settings study).
The study (design and analysis options) is the one stored in DIR/{rq.RESULTS_FILE}; no model run
is repeated."""
    parser.add_argument("dir", metavar="DIR", help="output directory of 'recoil-uq run'")
    parser.set_defaults(handler=_analyze)


def _analyze(args: argparse.Namespace) -> int:
    result = rq.analyze_dir(args.dir)
    _print_analysis(result)
    return 0


# --- report ---------------------------------------------------------------------------------


def _add_report(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.description = f"""\
Write DIR/report.html for the study stored in DIR ({rq.RESULTS_FILE} and {rq.INDICES_FILE} of
'recoil-uq run'): one self-contained HTML file (figures embedded, no network resource) with
the study's summary and provenance, its figures and sortable tables, and the failed runs.

For a study holding the runs of Section 4.4 of Wang & Gao (2019) (studies/section_4_4.toml)
the report also compares every published number and claim with ours, and the comparison is
written on its own as DIR/reproduction.html."""
    parser.add_argument("dir", metavar="DIR", help="output directory of 'recoil-uq run'")
    parser.set_defaults(handler=_report)


def _report(args: argparse.Namespace) -> int:

    path = rq.write_report(args.dir)
    print(f"{path}: report")
    if (path.parent / rq.REPRODUCTION_FILE).is_file():
        print(f"{path.parent / rq.REPRODUCTION_FILE}: Section 4.4 reproduction")
    return 0


# --- nightly --------------------------------------------------------------------------------

EXIT_DRIFT = 1


def _add_nightly(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.description = """\
Run every study of the nightly configuration into OUT/YYYY-MM-DD/<study>/ (results,
analysis, report.html), append the night to OUT/history.json and rewrite OUT/index.html:
the history of the nights, their key figures (base-case clearances, P(collision), the
sensitivity rankings) and the drift flags against the previous night.

Exit code: 0 no drift, 1 drift (a key figure moved beyond its tolerance, a ranking changed,
more runs failed, or a study did not finish), 2 bad input (configuration, study file,
history file), before any study runs. See docs/nightly.md for scheduling."""
    parser.add_argument(
        "--config",
        metavar="FILE",
        default="studies/nightly.toml",
        help="nightly configuration (default: studies/nightly.toml)",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="reports",
        help="where the nights, history.json and index.html go (default: reports)",
    )
    parser.add_argument(
        "--date",
        metavar="YYYY-MM-DD",
        default=None,
        help="the night to record (default: today, UTC); an existing night "
        "of that date is replaced",
    )
    parser.add_argument(
        "--n-jobs",
        metavar="N",
        type=_jobs,
        default=None,
        help="worker processes per study (default: the configuration's n_jobs)",
    )
    parser.set_defaults(handler=_nightly)


def _nightly(args: argparse.Namespace) -> int:

    result = rq.run_nightly(args.config, args.out, args.date, n_jobs=args.n_jobs)
    for name, record in result.entry["studies"].items():
        print(f"{name}: {record['status']} ({record['elapsed_s']} s)")
    print(f"{result.index_path}: index of {result.date}")
    if result.drift:
        print(
            f"{PROG}: drift: {len(result.drift)} flag(s) against "
            f"{result.entry.get('compared_with') or 'nothing'}:",
            file=sys.stderr,
        )
        for flag in result.drift:
            print(f"  {flag['study']}: {flag['label']}: {flag['message']}", file=sys.stderr)
        return EXIT_DRIFT
    return 0


# --------------------------------------------------------------------------------------------

#: Each command's name, one-line help and adder, in the order of ``recoil-uq --help``.
_COMMANDS: tuple[tuple[str, str, Callable[[argparse.ArgumentParser], None]], ...] = (
    ("simulate", "solve one disconnection case and print its verdict and metrics", _add_simulate),
    ("run", "run (or resume) a study and analyse it", _add_run),
    ("analyze", "analyse the results of a finished run again", _add_analyze),
    ("report", "write the HTML report of a finished run", _add_report),
    ("nightly", "run the nightly studies, their reports and the drift check", _add_nightly),
)


def build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog=PROG,
        description="Sensitivity and uncertainty studies of drilling-riser recoil "
        "after an emergency disconnection (Wang & Gao 2019 model).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {rq.__version__}")
    _add_verbosity(parser, None)
    subparsers = parser.add_subparsers(
        title="commands", dest="command", metavar="COMMAND", parser_class=_Command
    )
    for name, help_, add in _COMMANDS:
        subparsers.add_parser(name, help=help_).adder = add
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"{PROG}: warning: {message}", file=sys.stderr if file is None else file)


class _LineFormatter(logging.Formatter):
    """``recoil-uq: warning: <message>``, like the warnings and the errors."""

    def format(self, record: logging.LogRecord) -> str:
        return f"{PROG}: {record.levelname.lower()}: {record.getMessage()}"


@contextlib.contextmanager
def _verbosity(quiet: bool, verbose: int) -> Iterator[None]:
    """Inside the block, the ``recoil_uq`` loggers print on stderr from WARNING (ERROR with
    ``quiet``, INFO with ``-v``, DEBUG with ``-vv``); ``quiet`` also silences the warnings."""
    level = (
        logging.ERROR
        if quiet
        else logging.DEBUG
        if verbose >= 2
        else logging.INFO
        if verbose
        else logging.WARNING
    )
    logger = logging.getLogger("recoil_uq")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_LineFormatter())
    previous = logger.level
    logger.addHandler(handler)
    logger.setLevel(level)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            if quiet:
                warnings.simplefilter("ignore")
            yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as error:
        print(error, file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as stop:  # --help, --version
        return stop.code if isinstance(stop.code, int) else 0
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    with _verbosity(bool(args.quiet), int(args.verbose or 0)):
        try:
            with _sigterm_as_interrupt():
                return args.handler(args)
        except rq.RecoilUQError as error:
            print(f"{PROG}: error: {error}", file=sys.stderr)
            return EXIT_USAGE
        except _Terminated:
            print(
                f"{PROG}: terminated (SIGTERM); run the same command again to resume",
                file=sys.stderr,
            )
            return EXIT_TERMINATED
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted; run the same command again to resume", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # the reader of stdout left (`recoil-uq simulate | head`)
            with contextlib.suppress(OSError):
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
