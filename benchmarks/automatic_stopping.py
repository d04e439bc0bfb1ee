"""Automatic stopping of a Sobol' study beside the fixed-N run: N reached, runs, wall time.

Runs ``studies/sobol.toml`` (by default) twice, each in a fresh subprocess and output
directory, with ``--jobs`` worker processes:

- fixed: the study as it is (``design.n``, or ``--n``);
- stop: the same study started at ``--start-n`` with
  ``[design] stop = { ci_width = --ci-width, max_n = --max-n }``: N doubles until every S1 and
  ST interval is at most ci_width wide or N = max_n (docs/studies.md).

and prints, for each: N reached, model runs, wall time of ``run_study`` (solve, results,
analysis, convergence.nc; without interpreter start and imports), runs per second, the stop
reason and the widest S1/ST interval (full width). ``--first-order`` drops the second-order
sampling (n (G + 2) runs instead of n (2 G + 2)) for a quicker variant.

Usage::

    python benchmarks/automatic_stopping.py                       # the issue's rule, 2 cores
    python benchmarks/automatic_stopping.py --n 256 --start-n 64 --ci-width 0.3 \\
        --max-n 1024 --first-order                                # a small variant
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study_throughput import REPO, run_once, with_base_samples  # noqa: E402

_CHILD = r"""
import json, sys, time
from recoil_uq.study.convergence import widest_interval
from recoil_uq.study.pipeline import run_study

study_path, out, n_jobs = sys.argv[1], sys.argv[2], int(sys.argv[3])
start = time.perf_counter()
result = run_study(study_path, out, n_jobs=n_jobs, progress=False)
wall = time.perf_counter() - start
attrs = result.indices.attrs
print(json.dumps({"n": int(attrs["n_base_samples"]), "runs": result.results.sizes["sample"],
                  "wall": wall, "reason": attrs.get("stop_reason", "fixed N"),
                  "stages": attrs.get("stop_stages", str(attrs["n_base_samples"])),
                  "widest": widest_interval(result.indices)[0]}))
"""


def with_stop(text: str, ci_width: float, max_n: int) -> str:
    """The study text with ``stop = {...}`` added at the top of its ``[design]`` table."""
    new, count = re.subn(
        r"^(\s*\[design\]\s*\n)",
        rf"\g<1>stop = {{ ci_width = {ci_width!r}, max_n = {max_n} }}\n",
        text,
        count=1,
        flags=re.MULTILINE,
    )
    if count != 1 or tomllib.loads(new)["design"]["stop"]["max_n"] != max_n:
        raise SystemExit("could not add design.stop")
    return new


def first_order_only(text: str) -> str:
    """The study text with second-order sampling and analysis switched off."""
    text = re.sub(
        r"^(\s*(?:calc_)?second_order\s*=\s*)true", r"\g<1>false", text, flags=re.MULTILINE
    )
    data = tomllib.loads(text)
    if data["design"].get("second_order") or data.get("analysis", {}).get("calc_second_order"):
        raise SystemExit("could not switch off second order")
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--study", type=Path, default=REPO / "studies" / "sobol.toml")
    parser.add_argument(
        "--n", type=int, default=None, help="design.n of the fixed run (default: the study's)"
    )
    parser.add_argument(
        "--start-n",
        type=int,
        default=None,
        help="design.n the automatic run starts from (default: --n)",
    )
    parser.add_argument("--ci-width", type=float, default=0.05)
    parser.add_argument("--max-n", type=int, default=65536)
    parser.add_argument("--jobs", type=int, default=2, help="n_jobs of both runs")
    parser.add_argument(
        "--first-order", action="store_true", help="no second-order sampling (a quicker variant)"
    )
    args = parser.parse_args(argv)
    text = args.study.read_text(encoding="utf-8")
    if args.first_order:
        text = first_order_only(text)
    n = args.n or tomllib.loads(text)["design"]["n"]
    start = args.start_n or n
    variants = {
        "fixed": with_base_samples(text, n),
        "stop": with_stop(with_base_samples(text, start), args.ci_width, args.max_n),
    }
    print(
        f"{args.study.name}{' (first order only)' if args.first_order else ''}: "
        f"{os.cpu_count()} cores, n_jobs = {args.jobs}; stop = {{ ci_width = "
        f"{args.ci_width:g}, max_n = {args.max_n} }} from N = {start}"
    )
    header = (
        f"{'run':>6} {'N':>6} {'runs':>7} {'wall s':>8} {'runs/s':>7} "
        f"{'widest':>7}  {'stop reason':<12} stages"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory(prefix="recoil_uq_stop_") as tmp:
        for name, variant in variants.items():
            study = Path(tmp, f"{name}.toml")
            study.write_text(variant, encoding="utf-8")
            row = run_once(study, Path(tmp, f"out_{name}"), args.jobs, child=_CHILD)
            print(
                f"{name:>6} {row['n']:>6} {row['runs']:>7} {row['wall']:>8.1f} "
                f"{row['runs'] / row['wall']:>7.0f} {row['widest']:>7.3f}  "
                f"{row['reason']:<12} {row['stages']}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
