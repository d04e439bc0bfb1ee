"""Command line: ``recoil-uq <command> ...`` (argparse only; the work is in the library).

Each command is a pair of small functions: ``_add_<command>(subparsers)`` declares its
arguments and sets ``handler``; ``_<command>(args) -> int`` calls the library. Add a command
by writing the pair and listing the adder in :data:`_COMMANDS`.

Bad input (a study file, an option, an output directory that belongs to another study) gives
one line ``recoil-uq: error: <file>: <key>: <value>: ... allowed ...`` on stderr and exit
code 2, before any work starts. Other exceptions are bugs and keep their traceback.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Callable, Sequence

from . import __version__
from .params import ParameterError
from .pipeline import INDICES_FILE, RESULTS_FILE, RunError, analyze_dir, run_study
from .study import StudyError

__all__ = ["main", "build_parser"]

PROG = "recoil-uq"
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

#: The project's own input errors: reported in one line, exit code 2.
_INPUT_ERRORS = (StudyError, ParameterError, RunError)


class _UsageError(Exception):
    """argparse found bad command-line syntax (the message is ready to print)."""


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message: str):  # one line instead of argparse's usage + message
        raise _UsageError(f"{PROG}: error: {message} (see '{self.prog} --help')")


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
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: a non-zero integer "
                                         "(1: serial, -1: all cores, -2: all but one)")
    return value


# --- run ------------------------------------------------------------------------------------

def _add_run(subparsers) -> None:
    parser = subparsers.add_parser(
        "run", help="run (or resume) a study and analyse it",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="""\
Run every model run of the study file STUDY.toml, then analyse the results.

Writes into DIR:
  DIR/chunks/chunk_NNNNNN.nc  results of each chunk of runs, written as each chunk finishes
  DIR/results.nc              all runs: factors, metrics, status, provenance (study text,
                              seed, solver options, recoil_uq version, creation time)
  DIR/indices.nc              the analysis: Sobol' or Morris indices, uncertainty
                              statistics, or the sweep / grid tables
  DIR/study.toml              a copy of the study file

Resume: run the same command again after an interruption (Ctrl-C, a crash, a killed job).
Chunks already in DIR/chunks are reused, the others are computed; the result is the same
as that of an uninterrupted run. Unreadable chunks are recomputed. A DIR holding chunks or
results of a different study, design, solver options or recoil_uq version is refused
unless --fresh is given.

Everything is checked before any work starts; bad input leaves DIR untouched.""")
    parser.add_argument("study", metavar="STUDY.toml", help="study file (see docs/studies.md)")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="output directory (created when missing)")
    parser.add_argument("--n-jobs", metavar="N", type=_jobs, default=1,
                        help="worker processes as in joblib: 1 serial (default), -1 all cores, "
                             "-2 all but one")
    parser.add_argument("--chunk-size", metavar="N", type=_positive_int, default=None,
                        help="model runs per chunk (one solver call each); default: the "
                             "study's chunk_size, or that of the chunks already in DIR")
    parser.add_argument("--fresh", action="store_true",
                        help="discard the chunks already in DIR and start over (after the "
                             "study file and options were checked)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (it is shown only when stderr is a terminal)")
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    result = run_study(args.study, args.out, n_jobs=args.n_jobs, chunk_size=args.chunk_size,
                       fresh=args.fresh, progress=not args.no_progress)
    n = result.results.sizes["sample"]
    print(f"{result.results_path}: {n} runs "
          f"({int((result.results['status'] != 'ok').sum())} failed)")
    print(f"{result.indices_path}: analysis")
    return 0


# --- analyze --------------------------------------------------------------------------------

def _add_analyze(subparsers) -> None:
    parser = subparsers.add_parser(
        "analyze", help="analyse the results of a finished run again",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=f"""\
Analyse DIR/{RESULTS_FILE} of a finished 'recoil-uq run' again and rewrite DIR/{INDICES_FILE}.
The study (design and analysis options) is the one stored in DIR/{RESULTS_FILE}; no model run
is repeated.""")
    parser.add_argument("dir", metavar="DIR", help="output directory of 'recoil-uq run'")
    parser.set_defaults(handler=_analyze)


def _analyze(args: argparse.Namespace) -> int:
    result = analyze_dir(args.dir)
    print(f"{result.indices_path}: analysis")
    return 0


# --------------------------------------------------------------------------------------------

#: One adder per command, in the order of ``recoil-uq --help``.
_COMMANDS: tuple[Callable, ...] = (_add_run, _add_analyze)


def build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog=PROG, description="Sensitivity and uncertainty studies of drilling-riser recoil "
                               "after an emergency disconnection (Wang & Gao 2019 model).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    for add in _COMMANDS:
        add(subparsers)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"{PROG}: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: "Sequence[str] | None" = None) -> int:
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
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            return args.handler(args)
        except _INPUT_ERRORS as error:
            print(f"{PROG}: error: {error}", file=sys.stderr)
            return EXIT_USAGE
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted; run the same command again to resume",
                  file=sys.stderr)
            return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
