"""Throughput and peak memory of a study end to end: sampling, solving, storing, analysing.

Runs ``studies/sobol.toml`` (by default) with its number of base samples ``design.n`` set to
each ``--n`` value and with each ``--jobs`` value, every run in a fresh subprocess and a fresh
output directory, and prints a table:

- wall: ``recoil_uq.study.pipeline.run_study`` (design, chunked parallel solve, results.nc,
  analysis, indices.nc), without the interpreter start and imports;
- runs/s: model runs per second of that wall time;
- design / analysis: the time of ``build_design`` and of ``analyze_dir`` (timed again
  separately, the analysis reading results.nc back);
- driver / worker peak RSS: ``getrusage`` maximum resident set size of the driver process and
  of its largest worker process. The chunks keep the workers flat; the driver grows only by
  the combined results (a few hundred bytes per run of scalar metrics).

Usage::

    python benchmarks/study_throughput.py                     # n = 256 and 1024, jobs 1 and 2
    python benchmarks/study_throughput.py --n 64 256 --jobs 1 2 4 --study studies/morris.toml
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, resource, sys, time
from recoil_uq.study.plan import build_design
from recoil_uq.study.pipeline import analyze_dir, run_study
from recoil_uq.study.parser import load_study

study_path, out, n_jobs = sys.argv[1], sys.argv[2], int(sys.argv[3])
start = time.perf_counter()
design = build_design(load_study(study_path))
design_time = time.perf_counter() - start
start = time.perf_counter()
result = run_study(study_path, out, n_jobs=n_jobs, progress=False)
wall = time.perf_counter() - start
start = time.perf_counter()
analyze_dir(out)
analysis_time = time.perf_counter() - start
try:  # stop the worker processes so that getrusage counts them as waited-for children
    from joblib.externals.loky import get_reusable_executor
    get_reusable_executor().shutdown(wait=True)
except ImportError:
    pass
scale = 1.0 if sys.platform == "darwin" else 1024.0  # ru_maxrss: bytes on macOS, else KiB
print(json.dumps({
    "runs": len(design), "wall": wall, "design": design_time, "analysis": analysis_time,
    "driver_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale,
    "worker_rss": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * scale,
    "results_bytes": result.results_path.stat().st_size,
    "failed": int((result.results["status"] != "ok").sum()),
}))
"""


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


def run_once(study: Path, out: Path, n_jobs: int, child: str = _CHILD) -> dict:
    """Run the ``child`` script on ``study`` in a fresh process; its last stdout line (JSON)."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p
        ),
    }
    done = subprocess.run(
        [sys.executable, "-c", child, str(study), str(out), str(n_jobs)],
        env=env,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise SystemExit(f"run failed (n_jobs={n_jobs}, {study}):\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--study", type=Path, default=REPO / "studies" / "sobol.toml")
    parser.add_argument(
        "--n",
        type=int,
        nargs="+",
        default=[256, 1024],
        help="values of design.n (Sobol': powers of two)",
    )
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2], help="n_jobs values")
    args = parser.parse_args(argv)
    text = args.study.read_text(encoding="utf-8")
    mib = 1024.0**2
    print(f"{args.study.name}: {os.cpu_count()} cores")
    header = (
        f"{'n':>6} {'runs':>7} {'jobs':>4} {'wall s':>8} {'runs/s':>8} {'design s':>8} "
        f"{'analysis s':>10} {'driver MiB':>10} {'worker MiB':>10} {'results MiB':>11} "
        f"{'failed':>6}"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory(prefix="recoil_uq_bench_") as tmp:
        for n in args.n:
            study = Path(tmp, f"n{n}.toml")
            study.write_text(with_base_samples(text, n), encoding="utf-8")
            for jobs in args.jobs:
                row = run_once(study, Path(tmp, f"out_n{n}_j{jobs}"), jobs)
                print(
                    f"{n:>6} {row['runs']:>7} {jobs:>4} {row['wall']:>8.1f} "
                    f"{row['runs'] / row['wall']:>8.0f} {row['design']:>8.2f} "
                    f"{row['analysis']:>10.2f} {row['driver_rss'] / mib:>10.0f} "
                    f"{row['worker_rss'] / mib:>10.0f} {row['results_bytes'] / mib:>11.2f} "
                    f"{row['failed']:>6}",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
