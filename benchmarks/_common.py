"""Helpers shared by the throughput benchmarks (not a benchmark itself).

- :data:`REPO` and :func:`use_this_tree`: the benchmarks time the package of the tree they
  sit in (put first on ``sys.path``; an installed ``recoil_uq`` elsewhere is not used), and
  import the independent references of ``tests/support``;
- :func:`add_baseline_arguments`, :func:`baseline_tree` and :class:`Baseline`: the numpy
  solver the compiled kernel replaced (:data:`BASELINE_REVISION`, or any revision or source
  tree given with ``--baseline``), imported in a persistent child process that times
  ``simulate`` on the batches it is sent, so that its repeats interleave with the kernel's in
  one run;
- :class:`KernelProbe`: the kernel's own share of a ``simulate`` call (the mud and heave
  tabulation ``recoil_uq.model.kernel._tables``, the compiled loop ``integrate_batch``) and
  its accepted and rejected steps per sample (result columns ``layout.STEPS``,
  ``layout.REJECTED``), recorded per call by :meth:`KernelProbe.simulate`;
- :func:`largest_differences`: the largest difference of each output two solvers share;
- :func:`compile_times`: the kernel's compilation in a fresh process on an empty numba cache
  (``NUMBA_CACHE_DIR`` pointed at a new directory: numba's user-provided cache locator comes
  before the in-tree ``__pycache__`` one), then its load from that cache in another fresh
  process;
- :func:`per_sample`: the median of timed calls, per sample;
- :func:`load`: the load averages, printed with every table (the machine is shared).

CPU times are ``time.process_time()`` of the process that runs the solver (one thread), wall
times ``time.perf_counter()``.
"""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
#: The commit issue 18 started from: its numpy time loop is the one the compiled kernel
#: replaced. The kernel's own parent commit is ff591ea (``--baseline ff591ea`` times that).
BASELINE_REVISION = "795c81d"


def use_this_tree() -> None:
    """Import ``recoil_uq`` from this tree and the references from ``tests/support``."""
    for path in (REPO / "tests" / "support", REPO):
        if str(path) not in sys.path:
            sys.path.insert(0, str(path))


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} (1 / 5 / 15 min)"


def median(values) -> float:
    return statistics.median(values) if len(values) else float("nan")


def per_sample(runs: list, n: int, key: str = "cpu") -> float | None:
    """The median over ``runs`` (timed calls on ``n`` samples) of their ``key`` seconds, per
    sample; None without runs."""
    return median([run[key] for run in runs]) / n if runs else None


def tree_env(tree: Path, **extra: str) -> dict:
    """The environment of a child process that imports ``recoil_uq`` from ``tree`` only."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(tree)
    if Path(tree).resolve() != REPO:
        env["PYTHONDONTWRITEBYTECODE"] = "1"  # leave the baseline tree as it is
    env.update(extra)
    return env


def add_baseline_arguments(parser) -> None:
    """``--baseline`` (the numpy solver's tree or git revision) and ``--no-baseline``."""
    parser.add_argument(
        "--baseline",
        default=BASELINE_REVISION,
        help="the numpy solver to compare with: a source tree or a git revision of this "
        f"repository, exported to a temporary directory (default {BASELINE_REVISION}, the "
        "commit issue 18 started from)",
    )
    parser.add_argument("--no-baseline", action="store_true", help="skip the numpy solver")


@contextlib.contextmanager
def baseline_tree(spec: str | None):
    """The baseline source tree: ``spec`` itself if it is a directory, else the git revision
    ``spec`` of this repository exported to a temporary directory; None: no baseline."""
    if not spec:
        yield None
        return
    if Path(spec).is_dir():
        yield Path(spec).resolve()
        return
    with tempfile.TemporaryDirectory(prefix="recoil_uq_baseline_") as tmp:
        archive = Path(tmp, "tree.tar")
        with archive.open("wb") as out:
            subprocess.run(["git", "archive", spec], cwd=REPO, stdout=out, check=True)
        with tarfile.open(archive) as tar:
            tar.extractall(Path(tmp, "tree"), filter="data")
        yield Path(tmp, "tree")


_BASELINE_CHILD = r"""
import json, sys, time
import numpy as np
import recoil_uq
print(json.dumps({"file": recoil_uq.__file__}), flush=True)
for line in sys.stdin:
    job = json.loads(line)
    with np.load(job["samples"]) as data:
        samples = {k: data[k] for k in data.files}
    cpu, wall = time.process_time(), time.perf_counter()
    ds = recoil_uq.simulate(samples, **job["options"])
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    status = ds["status"].values.astype(str)
    names = [m for m in job["metrics"] if m in ds]
    np.savez(job["out"], status=status, **{m: ds[m].values for m in names})
    print(json.dumps({"cpu": cpu, "wall": wall, "failed": int((status != "ok").sum())}),
          flush=True)
"""


class Baseline:
    """``recoil_uq.simulate`` of another tree, in a persistent child process (one thread).

    :meth:`simulate` sends it a batch and returns its CPU and wall time, the number of
    samples not "ok", and the requested metrics.
    """

    def __init__(self, tree: Path, workdir: Path):
        self.tree, self.workdir = Path(tree), Path(workdir)
        self._calls = 0
        self.process = subprocess.Popen(
            [sys.executable, "-c", _BASELINE_CHILD],
            env=tree_env(self.tree),
            cwd=self.workdir,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.file = self._reply()["file"]
        if not Path(self.file).resolve().is_relative_to(self.tree.resolve()):
            raise SystemExit(f"the baseline imported {self.file}, not the tree {self.tree}")

    def _reply(self) -> dict:
        line = self.process.stdout.readline()
        if not line:
            raise SystemExit(f"the baseline process ({self.tree}) stopped")
        return json.loads(line)

    def simulate(self, samples: dict, options: dict, metrics=()) -> dict:
        self._calls += 1
        path = self.workdir / f"batch{self._calls}.npz"
        out = self.workdir / f"out{self._calls}.npz"
        np.savez(path, **{k: np.asarray(v, dtype=float) for k, v in samples.items()})
        job = {"samples": str(path), "options": options, "metrics": list(metrics), "out": str(out)}
        self.process.stdin.write(json.dumps(job) + "\n")
        self.process.stdin.flush()
        reply = self._reply()
        with np.load(out, allow_pickle=False) as data:
            reply["outputs"] = {k: data[k] for k in data.files}
        path.unlink()
        out.unlink()
        return reply

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.stdin.close()
            self.process.wait(timeout=60)


class KernelProbe:
    """Times the kernel's parts inside ``recoil_uq.simulate`` while active (a context).

    After each ``simulate`` call: ``tables`` and ``loop`` are the CPU seconds of the mud and
    heave tabulation and of the compiled loop, ``steps`` and ``rejected`` the accepted and
    rejected steps of every sample.
    """

    def __enter__(self):
        import recoil_uq.model.kernel as kernel
        import recoil_uq.model.kernel.layout as layout

        kernel.warm_up()  # before the wrapper: warm_up asks the compiled function itself
        self._kernel, self._layout = kernel, layout
        self._real = kernel.integrate_batch, kernel._tables
        real_loop, real_tables = self._real
        probe = self

        def loop(*arguments):
            start = time.process_time()
            done = real_loop(*arguments)
            probe.loop = time.process_time() - start
            probe.results = arguments[1]
            return done

        def tables(*arguments):
            start = time.process_time()
            done = real_tables(*arguments)
            probe.tables = time.process_time() - start
            return done

        loop.signatures = real_loop.signatures
        kernel.integrate_batch, kernel._tables = loop, tables
        return self

    def __exit__(self, *exc):
        self._kernel.integrate_batch, self._kernel._tables = self._real
        return False

    def simulate(self, samples: dict, options: dict) -> dict:
        """One timed ``recoil_uq.simulate`` call: its CPU and wall seconds, those of the loop
        and the tables, the steps and rejected steps per sample, the number of samples not
        "ok" and the dataset (``ds``)."""
        import recoil_uq

        cpu, wall = time.process_time(), time.perf_counter()
        ds = recoil_uq.simulate(samples, **options)
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        return {
            "cpu": cpu,
            "wall": wall,
            "loop": self.loop,
            "tables": self.tables,
            "steps": self.steps.copy(),
            "rejected": self.rejected.copy(),
            "failed": int((ds["status"] != "ok").sum()),
            "ds": ds,
        }

    @property
    def steps(self) -> np.ndarray:
        return self.results[:, self._layout.STEPS]

    @property
    def rejected(self) -> np.ndarray:
        return self.results[:, self._layout.REJECTED]


def largest_differences(a, b, ok: np.ndarray, units: dict) -> str:
    """max |a - b| over the samples ``ok`` of each output of ``units`` (name -> unit) that
    both ``a`` and ``b`` (datasets or dicts of arrays) have, as text."""
    out = []
    for name, unit in units.items():
        if name in a and name in b and ok.any():
            difference = np.abs(np.asarray(a[name])[ok] - np.asarray(b[name])[ok])
            out.append(f"{name} {np.nanmax(difference):.1e} {unit}")
    return ", ".join(out) or "-"


_COMPILE_CHILD = r"""
import json, os, time
start = time.perf_counter()
import recoil_uq
import recoil_uq.model.kernel as kernel
imported = time.perf_counter() - start
in_cache = kernel.is_compiled()
start, start_cpu = time.perf_counter(), time.process_time()
kernel.warm_up()
warm, warm_cpu = time.perf_counter() - start, time.process_time() - start_cpu
start = time.perf_counter()
recoil_uq.simulate({"phase_deg": [0.0]})
first = time.perf_counter() - start
cache = kernel.integrate_batch._cache._cache_path
print(json.dumps({"file": recoil_uq.__file__, "in_cache": in_cache, "import": imported,
                  "warm_up": warm, "warm_up_cpu": warm_cpu, "first_call": first,
                  "cache": cache,
                  "cache_files": sum(1 for f in os.listdir(cache) if f.endswith(".nbc"))}))
"""


def compile_times() -> dict:
    """The kernel compiled in a fresh process on an empty numba cache ("cold"), then loaded
    from that cache by a second fresh process ("cached"): for each, the process's wall time
    from start to exit, the import of the package, whether the cache held the kernel then
    (``is_compiled``), ``warm_up`` (wall and CPU), the first ``simulate`` call after it, the
    cache files and the kernel's log lines."""
    rows = {}
    with tempfile.TemporaryDirectory(prefix="recoil_uq_numba_cache_") as cache:
        for name in ("cold", "cached"):
            start = time.perf_counter()
            done = subprocess.run(
                [sys.executable, "-c", _COMPILE_CHILD],
                env=tree_env(REPO, NUMBA_CACHE_DIR=cache),
                cwd=cache,
                capture_output=True,
                text=True,
            )
            if done.returncode != 0:
                raise SystemExit(f"the compile-time child failed:\n{done.stderr}")
            row = json.loads(done.stdout.strip().splitlines()[-1])
            row["process"] = time.perf_counter() - start
            row["messages"] = [line for line in done.stderr.splitlines() if "kernel" in line]
            if not Path(row["file"]).resolve().is_relative_to(REPO):
                raise SystemExit(f"the compile-time child imported {row['file']}, not {REPO}")
            if not Path(row["cache"]).resolve().is_relative_to(Path(cache).resolve()):
                raise SystemExit(f"numba cached in {row['cache']}, not in {cache}")
            rows[name] = row
    return rows


def print_compile_times(rows: dict) -> None:
    print(
        "compile cost of the kernel (fresh processes, NUMBA_CACHE_DIR = a new directory; "
        f"{load()}):"
    )
    header = (
        f"  {'cache':>7} {'process s':>9} {'import s':>8} {'in cache':>8} {'warm_up s':>9} "
        f"{'warm_up CPU s':>13} {'1st simulate s':>14} {'cache files':>11}  message"
    )
    print(header)
    for name, row in rows.items():
        print(
            f"  {name:>7} {row['process']:>9.2f} {row['import']:>8.2f} "
            f"{'yes' if row['in_cache'] else 'no':>8} {row['warm_up']:>9.2f} "
            f"{row['warm_up_cpu']:>13.2f} {row['first_call']:>14.3f} {row['cache_files']:>11}  "
            f"{' | '.join(row['messages']) or '-'}"
        )
    print(
        "  (cold: numba compiles every kernel function and writes the cache; cached: the next "
        "process loads it. The per-sample times below exclude both: warm_up ran first.)"
    )
