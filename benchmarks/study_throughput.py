"""Throughput of a study end to end (sampling, solving, storing, analysing) through the
compiled kernel, beside the numpy solver it replaced, other formulations of the same design
and a per-sample ``solve_ivp`` loop, with the compile cost of a cold cache apart.

Runs ``studies/sobol.toml`` (by default; ``--study``) with ``design.n`` set to each ``--n``
(a study without ``design.n``, such as ``studies/operability.toml``, runs as it is), every
run ``recoil_uq.study.pipeline.run_study`` in a fresh subprocess and output directory. Rows:

- ``kernel``: this tree, the numba cache warm, for each ``--jobs``;
- ``kernel cold``: this tree on an empty numba cache (``NUMBA_CACHE_DIR`` a new directory),
  ``--cold-jobs`` workers: the pipeline compiles the kernel once in the parent before the
  workers start (``warm_up_kernel``), the workers load it. Its "warm-up" column is that
  compilation (on the warm rows: the cache load), "msgs" the number of compile messages on
  the run's stderr (1: the parent's only) and "late" the cache files written after the
  parent's warm-up (0: no worker compiled);
- ``numpy``: the same study through the numpy solver of ``--baseline`` (by default
  ``_common.BASELINE_REVISION``, the commit issue 18 started from), with the largest
  ``--jobs``;
- ``kernel <formulation>``: the same study file with ``[solver]`` set to another of
  ``--formulations`` (paper, fb: force balance, fb_valve: with the anti-recoil valve),
  where its factors allow it;
- ``solve_ivp``: the independent per-sample references (``tests/support``) on the first
  ``--reference`` rows of the design, projected to the study's runs on the largest
  ``--jobs`` (CPU per run x runs / jobs; regular heave only).

Columns: wall (``run_study``: design, chunked parallel solve, results.nc, analysis), process
(the subprocess from start to exit: interpreter, imports, compile), CPU (driver + workers,
``getrusage``; the workers are shut down first so that they count), CPU per run, runs/s,
design and analysis (``build_design`` and ``analyze_dir`` timed again alone), peak RSS of
the driver and of its largest worker, the size of results.nc, failed runs.

Usage (a default run took 4 minutes on 2 shared cores, the operability study 2.6)::

    python benchmarks/study_throughput.py                  # sobol.toml, n = 256, jobs 1 and 2
    python benchmarks/study_throughput.py --study studies/operability.toml --jobs 2 \\
        --no-baseline --formulations --cold-jobs 0       # the operability study as shipped
    python benchmarks/study_throughput.py --study studies/engineering_sobol.toml --n 1024 \\
        --jobs 2 --no-baseline --cold-jobs 0

The figures measured with it, and their load: docs/sea_states.md §4 (the operability study)
and docs/engineering.md §6 (engineering_sobol at N = 1024), both "Cost".
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
    REPO,
    add_baseline_arguments,
    baseline_tree,
    load,
    median,
    tree_env,
    use_this_tree,
)

#: The start of the kernel's compile message (``recoil_uq.model.kernel.warm_up``).
COMPILING = "compiling the solver kernel"
MIB = 1024.0**2

_CHILD = r"""
import json, os, resource, sys, time
from recoil_uq.study.plan import build_design
from recoil_uq.study.parser import load_study
import recoil_uq.study.pipeline as pipeline

study_path, out, n_jobs = sys.argv[1], sys.argv[2], int(sys.argv[3])
warmed = {}
if hasattr(pipeline, "warm_up_kernel"):  # the kernel's tree: note when the parent warmed up
    real_warm_up = pipeline.warm_up_kernel
    def warm_up_kernel():
        start = time.perf_counter()
        real_warm_up()
        warmed.update(end=time.time(), seconds=time.perf_counter() - start)
    pipeline.warm_up_kernel = warm_up_kernel
start = time.perf_counter()
design = build_design(load_study(study_path))
design_time = time.perf_counter() - start
cpu, start = time.process_time(), time.perf_counter()
result = pipeline.run_study(study_path, out, n_jobs=n_jobs, progress=False)
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
start = time.perf_counter()
pipeline.analyze_dir(out)
analysis_time = time.perf_counter() - start
try:  # stop the worker processes so that getrusage counts them as waited-for children
    from joblib.externals.loky import get_reusable_executor
    get_reusable_executor().shutdown(wait=True)
except ImportError:
    pass
children = resource.getrusage(resource.RUSAGE_CHILDREN)
scale = 1.0 if sys.platform == "darwin" else 1024.0  # ru_maxrss: bytes on macOS, else KiB
late = None
cache = os.environ.get("NUMBA_CACHE_DIR")
if cache and "end" in warmed:
    late = sum(1 for root, _, files in os.walk(cache) for f in files
               if os.path.getmtime(os.path.join(root, f)) > warmed["end"])
print(json.dumps({
    "runs": len(design), "wall": wall, "design": design_time, "analysis": analysis_time,
    "cpu": cpu + children.ru_utime + children.ru_stime,
    "driver_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale,
    "worker_rss": children.ru_maxrss * scale,
    "results_bytes": result.results_path.stat().st_size,
    "failed": int((result.results["status"] != "ok").sum()),
    "warm_up": warmed.get("seconds"), "late": late,
}))
"""

#: name -> the [solver] keys of that formulation
FORMULATIONS = {
    "paper": {"formulation": '"wang_gao_2019"'},
    "fb": {"formulation": '"force_balance"', "anti_recoil": "false"},
    "fb_valve": {"formulation": '"force_balance"', "anti_recoil": "true"},
}


def with_base_samples(text: str, n: int) -> str:
    """The study text with ``design.n`` replaced by ``n`` (the rest byte for byte)."""
    out, table, replaced = [], "", False
    for line in text.splitlines(keepends=True):
        header = re.match(r"\s*\[([^\[\]]+)\]", line)
        if header:
            table = header.group(1).strip()
        if table == "design" and re.match(r"\s*n\s*=", line):
            line = re.sub(r"=\s*[0-9_]+", f"= {n}", line, count=1)
            replaced = True
        out.append(line)
    if not replaced:
        raise SystemExit("the study has no design.n to change")
    new = "".join(out)
    if tomllib.loads(new)["design"]["n"] != n:
        raise SystemExit("could not set design.n")
    return new


def formulation_of(text: str) -> str:
    solver = tomllib.loads(text).get("solver", {})
    if solver.get("formulation", "wang_gao_2019") == "wang_gao_2019":
        return "paper"
    return "fb_valve" if solver.get("anti_recoil") else "fb"


def with_formulation(text: str, name: str) -> str:
    """The study text with its ``[solver]`` formulation keys those of ``name``."""
    keys = [f"{k} = {v}\n" for k, v in FORMULATIONS[name].items()]
    out, table, seen = [], "", False
    for line in text.splitlines(keepends=True):
        header = re.match(r"\s*\[([^\[\]]+)\]", line)
        if header:
            table = header.group(1).strip()
            out.append(line)
            if table == "solver":
                out.extend(keys)
                seen = True
            continue
        if table == "solver" and re.match(r"\s*(formulation|anti_recoil)\s*=", line):
            continue
        out.append(line)
    new = "".join(out) + ("" if seen else "\n[solver]\n" + "".join(keys))
    if formulation_of(new) != name:
        raise SystemExit(f"could not set the formulation {name}")
    return new


def run_once(study: Path, out: Path, n_jobs: int, tree: Path, env: dict | None = None) -> dict:
    """Run :data:`_CHILD` on ``study`` in a fresh process importing ``recoil_uq`` from
    ``tree``: its last stdout line (JSON), with ``process`` (its wall time from start to
    exit) and ``stderr``; a failed run (a study the formulation refuses) ``{"error": its
    last stderr line}``."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, str(study), str(out), str(n_jobs)],
        env=tree_env(tree, **(env or {})),
        cwd=out.parent,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines() or ["no message"]
        return {"error": lines[-1]}
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row["process"] = time.perf_counter() - start
    row["stderr"] = done.stderr
    return row


def reference_per_run(study_text: str, study: Path, count: int) -> dict | None:
    """CPU seconds per run of the solve_ivp references on the design's first rows, or None
    where they do not apply (irregular heave, solver keys they do not take)."""
    use_this_tree()
    from engineering_reference import reference_force_balance
    from reference_model import reference_solve

    from recoil_uq.study.parser import load_study
    from recoil_uq.study.plan import build_design

    loaded = load_study(study)
    solver = dict(loaded.solver)
    if solver.pop("heave", "regular") != "regular":
        return None
    formulation = formulation_of(study_text)
    taken = {"duration", "dat_model", "drag", "mud_friction_sign", "frontal_force_sign"}
    if set(solver) - taken - {"formulation", "anti_recoil", "collision_margin"}:
        return None
    options = {k: v for k, v in solver.items() if k in taken}
    rows = build_design(loaded).samples.iloc[:count]
    costs = []
    for _, row in rows.iterrows():
        factors = {k: float(v) for k, v in row.items()}
        start = time.process_time()
        if formulation == "paper":
            reference_solve(**factors, **options)
        else:
            reference_force_balance(**factors, **options, anti_recoil=formulation == "fb_valve")
        costs.append(time.process_time() - start)
    return {"cost": median(costs), "rows": len(costs)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--study", type=Path, default=REPO / "studies" / "sobol.toml")
    parser.add_argument(
        "--n",
        type=int,
        nargs="+",
        default=[256],
        help="values of design.n (Sobol': powers of two; ignored for a study without one)",
    )
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2], help="n_jobs values")
    parser.add_argument(
        "--cold-jobs",
        type=int,
        default=2,
        help="n_jobs of the cold-cache run (0: none)",
    )
    add_baseline_arguments(parser)
    parser.add_argument(
        "--formulations",
        nargs="*",
        default=list(FORMULATIONS),
        choices=list(FORMULATIONS),
        help="other formulations of the same study (default all; none: no value)",
    )
    parser.add_argument(
        "--reference", type=int, default=4, help="design rows solved by solve_ivp (0: none)"
    )
    args = parser.parse_args(argv)
    text = args.study.read_text(encoding="utf-8")
    own = formulation_of(text)
    has_n = "n" in tomllib.loads(text).get("design", {})
    jobs = max(args.jobs)
    print(f"{args.study.name} ({own} formulation): {os.cpu_count()} cores; {load()}")
    warm = subprocess.run(  # the in-tree numba cache warm for the "kernel" rows
        [sys.executable, "-c", "import recoil_uq.model.kernel as k; k.warm_up()"],
        env=tree_env(REPO),
        capture_output=True,
        text=True,
        check=True,
    )
    if COMPILING in warm.stderr:
        print("  (the kernel's cache was cold: compiled once before the rows)")
    header = (
        f"{'n':>5} {'runs':>6} {'variant':>15} {'jobs':>4} {'wall s':>7} {'process s':>9} "
        f"{'CPU s':>7} {'CPU ms/run':>10} {'runs/s':>7} {'design s':>8} {'analysis s':>10} "
        f"{'driver MiB':>10} {'worker MiB':>10} {'results MiB':>11} {'failed':>6} "
        f"{'warm-up s':>9} {'msgs':>4} {'late':>4}"
    )
    print(header)
    print("-" * len(header))
    with (
        baseline_tree(None if args.no_baseline else args.baseline) as base,
        tempfile.TemporaryDirectory(prefix="recoil_uq_bench_") as tmp,
    ):
        for n in args.n if has_n else [None]:
            study_text = with_base_samples(text, n) if has_n else text
            label = f"{n}" if has_n else "-"
            study = Path(tmp, f"n{label}.toml")
            study.write_text(study_text, encoding="utf-8")
            variants = [(f"kernel {own}", study, REPO, j, None) for j in args.jobs]
            if args.cold_jobs:
                variants.append(("kernel cold", study, REPO, args.cold_jobs, "cold"))
            if base:
                variants.append((f"numpy {own}", study, base, jobs, None))
            for name in args.formulations or []:
                if name != own:
                    other = Path(tmp, f"n{label}_{name}.toml")
                    other.write_text(with_formulation(study_text, name), encoding="utf-8")
                    variants.append((f"kernel {name}", other, REPO, jobs, None))
            kernel = None  # the kernel row of the study's own formulation at the most jobs
            for variant, path, tree, n_jobs, cold in variants:
                out = Path(tmp, f"out_{label}_{variant.replace(' ', '_')}_{n_jobs}")
                if cold:
                    with tempfile.TemporaryDirectory(prefix="recoil_uq_numba_cache_") as cache:
                        row = run_once(path, out, n_jobs, tree, env={"NUMBA_CACHE_DIR": cache})
                else:
                    row = run_once(path, out, n_jobs, tree)
                print_row(label, variant, n_jobs, row)
                if variant == f"kernel {own}" and n_jobs == jobs and "error" not in row:
                    kernel = row
            if args.reference and kernel:
                print_reference(label, study_text, study, args.reference, kernel, jobs)
    print(f"{load()}")
    print(
        "warm-up s: the parent's warm_up_kernel before the workers start (the cold row: the "
        "compilation; the others: the cache load); msgs: compile messages on the run's stderr "
        "(parent and workers); late: numba cache files written after the parent's warm-up (a "
        "worker compiling would write them)"
    )
    return 0


def print_reference(label, study_text, study, count, kernel, jobs) -> None:
    ref = reference_per_run(study_text, study, count)
    if ref is None:
        print(f"{label:>5} {'':>6} {'solve_ivp':>15}  not applicable to this study")
        return
    runs = kernel["runs"]
    print(
        f"{label:>5} {runs:>6} {'solve_ivp':>15} {jobs:>4} {ref['cost'] * runs / jobs:>7.0f} "
        f"{'':>9} {ref['cost'] * runs:>7.0f} {ref['cost'] * 1e3:>10.1f}   (projected from "
        f"{ref['rows']} rows: {ref['cost'] / (kernel['cpu'] / runs):.0f} x the kernel's CPU "
        "per run)"
    )


def print_row(label, variant, n_jobs, row) -> None:
    if "error" in row:
        print(f"{label:>5} {'':>6} {variant:>15} {n_jobs:>4}  refused: {row['error']}", flush=True)
        return
    warm_up, late = row.get("warm_up"), row.get("late")
    print(
        f"{label:>5} {row['runs']:>6} {variant:>15} {n_jobs:>4} {row['wall']:>7.1f} "
        f"{row['process']:>9.1f} {row['cpu']:>7.1f} {row['cpu'] / row['runs'] * 1e3:>10.2f} "
        f"{row['runs'] / row['wall']:>7.0f} {row['design']:>8.2f} {row['analysis']:>10.2f} "
        f"{row['driver_rss'] / MIB:>10.0f} {row['worker_rss'] / MIB:>10.0f} "
        f"{row['results_bytes'] / MIB:>11.2f} {row['failed']:>6} "
        f"{'-' if warm_up is None else f'{warm_up:.2f}':>9} {row['stderr'].count(COMPILING):>4} "
        f"{'-' if late is None else late:>4}",
        flush=True,
    )


if __name__ == "__main__":
    sys.exit(main())
