"""Scaling of the chunked runner: samples/s and peak memory on loky and on a local dask
cluster, for growing numbers of samples.

Each row is a fresh subprocess that solves ``N`` samples drawn uniformly from the §7 ranges
(seeded) with ``recoil_uq.study.runner.run_samples`` and ``recoil_uq.simulate`` (default solver
options unless given), in chunks, with ``--workers`` worker processes:

- ``loky``: joblib's process pool (``n_jobs = workers``);
- ``dask``: a ``distributed.LocalCluster`` of ``workers`` single-threaded processes, started
  and stopped inside the timed call (as ``recoil-uq run --backend dask`` does).

Columns:

- wall: the ``run_samples`` call (start of the workers, solving, writing every chunk file,
  reading them back and combining), without the interpreter start and imports;
- samples/s, and cost per sample in worker-milliseconds (wall x workers / N);
- marginal: the cost per sample between this row and the previous, smaller one of the same
  backend, (wall_N - wall_M) x workers / (N - M): the start-up cost drops out, so a flat
  marginal cost is a cost linear in the samples;
- driver / worker MiB: peak resident memory (``getrusage`` maxrss) of the driver and of its
  largest worker process. The workers hold one chunk at a time, so their peak is flat in N;
  the driver holds a few chunks in flight plus, at the end, the combined scalar results
  (~150 bytes per sample).

Usage::

    python benchmarks/scaling.py                               # 1k, 8k, 64k; loky and dask
    python benchmarks/scaling.py --samples 1000 8000 --backends loky --duration 5
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_CHILD = r"""
import functools, json, resource, sys, time
import numpy as np, pandas as pd
import recoil_uq
from recoil_uq.model.factors import FACTOR_NAMES, FACTORS
from recoil_uq.study.runner import run_samples

def main():
    n, backend, workers, chunk_size, chunk_dir = (int(sys.argv[1]), sys.argv[2],
                                                  int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
    options = json.loads(sys.argv[6])
    rng = np.random.default_rng(20261212)
    samples = pd.DataFrame({name: rng.uniform(FACTORS[name].low, FACTORS[name].high, n)
                            for name in FACTOR_NAMES})
    evaluate = functools.partial(recoil_uq.simulate, **options)
    start = time.perf_counter()
    ds = run_samples(samples, evaluate, chunk_dir=chunk_dir, chunk_size=chunk_size,
                     n_jobs=workers, backend=backend, progress=False)
    wall = time.perf_counter() - start
    if backend == "loky":  # stop the workers so that getrusage counts them as children
        from joblib.externals.loky import get_reusable_executor
        get_reusable_executor().shutdown(wait=True)
    scale = 1.0 if sys.platform == "darwin" else 1024.0  # ru_maxrss: bytes on macOS, else KiB
    print(json.dumps({
        "samples": n, "wall": wall, "failed": int((ds["status"] != "ok").sum()),
        "driver_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale,
        "worker_rss": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * scale,
        "result_bytes": int(ds.nbytes),
    }))

if __name__ == "__main__":
    main()
"""


def run_once(
    n: int, backend: str, workers: int, chunk_size: int, chunk_dir: Path, options: dict
) -> dict:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p
        ),
    }
    script = chunk_dir.parent / "child.py"  # a file: dask's spawned workers re-import __main__
    script.write_text(_CHILD, encoding="utf-8")
    done = subprocess.run(
        [
            sys.executable,
            str(script),
            str(n),
            backend,
            str(workers),
            str(chunk_size),
            str(chunk_dir),
            json.dumps(options),
        ],
        env=env,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise SystemExit(f"run failed ({backend}, {n} samples):\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, nargs="+", default=[1000, 8000, 64000])
    parser.add_argument("--backends", nargs="+", default=["loky", "dask"], choices=["loky", "dask"])
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes (default: all cores)",
    )
    parser.add_argument("--chunk-size", type=int, default=1024)
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="simulated time [s] (default: the solver's, 30 s)",
    )
    args = parser.parse_args(argv)
    options = {} if args.duration is None else {"duration": args.duration}
    mib = 1024.0**2
    print(
        f"{os.cpu_count()} cores, {args.workers} workers, chunks of {args.chunk_size}, "
        f"solver options {options or 'default'}"
    )
    header = (
        f"{'backend':>7} {'samples':>8} {'chunks':>6} {'wall s':>8} {'samples/s':>9} "
        f"{'ms/sample':>9} {'marginal':>8} {'driver MiB':>10} {'worker MiB':>10} "
        f"{'result MiB':>10} {'failed':>6}"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory(prefix="recoil_uq_scaling_") as tmp:
        for backend in args.backends:
            previous = None
            for n in sorted(args.samples):
                work = Path(tmp, f"{backend}_{n}")
                work.mkdir()
                row = run_once(n, backend, args.workers, args.chunk_size, work / "chunks", options)
                cost = row["wall"] * args.workers / n * 1e3
                marginal = (
                    ""
                    if previous is None
                    else f"{(row['wall'] - previous['wall']) * args.workers / (n - previous['samples']) * 1e3:.3f}"  # noqa: E501
                )
                chunks = -(-n // args.chunk_size)
                print(
                    f"{backend:>7} {n:>8} {chunks:>6} {row['wall']:>8.1f} "
                    f"{n / row['wall']:>9.0f} {cost:>9.3f} {marginal:>8} "
                    f"{row['driver_rss'] / mib:>10.0f} {row['worker_rss'] / mib:>10.0f} "
                    f"{row['result_bytes'] / mib:>10.1f} {row['failed']:>6}",
                    flush=True,
                )
                previous = row
    return 0


if __name__ == "__main__":
    sys.exit(main())
