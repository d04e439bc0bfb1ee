"""Per-sample cost of ``recoil_uq.simulate`` (the compiled kernel) against the numpy solver it
replaced, against a per-sample ``solve_ivp`` loop and between formulations, with the
kernel's compile time apart.

Three formulations on the same random samples (uniform over the factor ranges of model-spec
§7 and E9.1, 30 s regular heave, seeded): ``paper`` (the seven factors of §7), ``fb`` (force
balance, no valve: + top_tension_ratio, mud_density) and ``fb_valve`` (force balance with the
anti-recoil valve: + ars_delay, ars_ramp_time, ars_orifice_diameter). It prints:

1. the compile cost (unless ``--no-compile``): a fresh process on an empty numba cache
   (``NUMBA_CACHE_DIR`` a new directory) compiles the kernel, a second fresh process loads
   it from that cache (``_common.compile_times``);
2. per batch size ``--samples``, the median over ``--repeats`` of the CPU time per sample
   (``time.process_time``, one thread) of one ``simulate`` call, split into the compiled
   loop, the mud/heave tabulation and the rest (batch assembly, dataset), with the kernel's
   accepted steps (mean / median / max) and rejected steps per sample; its ratio to the
   paper formulation; and, for the ``--baseline-cases``, the numpy solver of ``--baseline``
   on the same samples, in a child process whose calls interleave with the kernel's
   repeats, with their ratio and the largest difference of the outputs;
3. the independent per-sample references (``tests/support/reference_model.py`` for the
   paper, ``engineering_reference.py`` for the force balance: scalar Python + DOP853 rtol
   1e-9) on the first ``--reference`` samples: CPU time per sample, its ratio to the
   kernel's, and the largest |kernel - reference| (and |numpy - reference|);
4. the issue-18 targets as measured: fb_valve <= 1.5 x paper (both kernel), numpy paper >=
   4 x kernel paper at each n.

The load averages are printed with every table: the machine may be shared, so read the
ratios (measured side by side) rather than the absolute times.

Usage (a default run took 3 minutes on 2 shared cores; the numpy solver on fb_valve adds
about 0.2-0.5 s per sample and repeat)::

    python benchmarks/solver_throughput.py
    python benchmarks/solver_throughput.py --samples 200 2000 --repeats 5 \\
        --baseline ff591ea --baseline-cases paper fb fb_valve --reference 20
    python benchmarks/solver_throughput.py --no-baseline --no-compile --samples 1000

The figures measured with it, and their load: docs/model.md §6 and docs/engineering.md §6
("Cost").
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
    Baseline,
    KernelProbe,
    add_baseline_arguments,
    baseline_tree,
    compile_times,
    largest_differences,
    load,
    median,
    per_sample,
    print_compile_times,
    use_this_tree,
)

use_this_tree()
import recoil_uq  # noqa: E402

#: The seven factors of model-spec §7.
PAPER_FACTORS = (
    "phase_deg",
    "water_depth",
    "heave_amplitude",
    "heave_frequency",
    "dat_stiffness_factor",
    "riser_outer_diameter",
    "riser_wall_thickness",
)
FB_FACTORS = PAPER_FACTORS + ("top_tension_ratio", "mud_density")
VALVE_FACTORS = FB_FACTORS + ("ars_delay", "ars_ramp_time", "ars_orifice_diameter")
#: name -> (factors, simulate options)
CASES = {
    "paper": (PAPER_FACTORS, {}),
    "fb": (FB_FACTORS, {"formulation": "force_balance"}),
    "fb_valve": (VALVE_FACTORS, {"formulation": "force_balance", "anti_recoil": True}),
}
#: Outputs compared between the solvers, with their units.
COMPARED = {
    "max_clearance": "m",
    "min_clearance": "m",
    "time_of_max_clearance": "s",
    "time_of_min_clearance": "s",
    "max_lmrp_velocity": "m/s",
    "highest_piston_displacement": "m",
    "max_lmrp_up_velocity": "m/s",
    "discharge_time": "s",
}


def random_samples(n: int, seed: int) -> dict[str, np.ndarray]:
    """Every factor of :data:`VALVE_FACTORS`, uniform over its study range; the cases take
    their columns of it, so they share the samples of their common factors."""
    rng = np.random.default_rng(seed)
    return {
        name: rng.uniform(recoil_uq.FACTORS[name].low, recoil_uq.FACTORS[name].high, n)
        for name in VALVE_FACTORS
    }


def reference_call(case: str, sample: dict, dat_model: str) -> dict:
    from engineering_reference import reference_force_balance
    from reference_model import reference_solve

    if case == "paper":
        return reference_solve(**sample, dat_model=dat_model)
    return reference_force_balance(**sample, dat_model=dat_model, anti_recoil=case == "fb_valve")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--samples", type=int, nargs="+", default=[200, 2000], help="batch sizes (default 200 2000)"
    )
    parser.add_argument(
        "--repeats", type=int, default=3, help="timed calls per case and batch (median)"
    )
    parser.add_argument(
        "--cases", nargs="+", default=list(CASES), choices=list(CASES), help="formulations"
    )
    add_baseline_arguments(parser)
    parser.add_argument(
        "--baseline-cases",
        nargs="+",
        default=["paper"],
        choices=list(CASES),
        help="cases run by the numpy solver too (default paper; fb_valve costs it about "
        "0.1-0.4 s per sample)",
    )
    parser.add_argument(
        "--reference",
        type=int,
        default=6,
        help="samples per case solved by the solve_ivp references (0: none)",
    )
    parser.add_argument("--dat-model", default="linear", choices=("linear", "nonlinear"))
    parser.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="the kernel's step tolerance (default its own)",
    )
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--no-compile", action="store_true", help="skip the compile-time measurement"
    )
    args = parser.parse_args(argv)
    print(f"recoil_uq from {Path(recoil_uq.__file__).parent}; {load()}")
    if not args.no_compile:
        print_compile_times(compile_times())
        print()
    common = {"dat_model": args.dat_model}
    kernel_options = dict(common, **({"tolerance": args.tolerance} if args.tolerance else {}))
    baseline_cases = [] if args.no_baseline else [c for c in args.baseline_cases if c in args.cases]
    kept = {}  # (case, n) -> kernel and baseline outputs of the last repeat
    summary = {}
    with (
        baseline_tree(args.baseline if baseline_cases else None) as tree,
        tempfile.TemporaryDirectory(prefix="recoil_uq_solver_bench_") as tmp,
        KernelProbe() as probe,
    ):
        baseline = Baseline(tree, Path(tmp)) if tree else None
        if baseline:
            print(f"baseline: {Path(baseline.file).parent} (numpy solver, child process)")
        try:
            for n in args.samples:
                batch = random_samples(n, args.seed)
                subsets = {case: {k: batch[k] for k in CASES[case][0]} for case in args.cases}
                for case in args.cases:  # warm-up: first calls, imports
                    few = {k: v[:2] for k, v in subsets[case].items()}
                    recoil_uq.simulate(few, **kernel_options, **CASES[case][1])
                    if case in baseline_cases:
                        baseline.simulate(few, dict(common, **CASES[case][1]))
                runs = {case: {"kernel": [], "numpy": []} for case in args.cases}
                loads = [load()]
                for _ in range(args.repeats):
                    for case in args.cases:
                        options = CASES[case][1]
                        runs[case]["kernel"].append(
                            probe.simulate(subsets[case], dict(kernel_options, **options))
                        )
                        if case in baseline_cases:
                            runs[case]["numpy"].append(
                                baseline.simulate(
                                    subsets[case], dict(common, **options), metrics=COMPARED
                                )
                            )
                loads.append(load())
                summary[n] = print_batch(n, args, runs, loads, kept)
        finally:
            if baseline:
                baseline.close()
    if args.reference:
        print_references(args, kept, summary)
    print_targets(summary)
    return 0


def print_batch(n, args, runs, loads, kept) -> dict:
    print(
        f"\nn = {n} samples (seed {args.seed}), {args.dat_model} DAT, 30 s regular heave; "
        f"median of {args.repeats} interleaved repeats, CPU ms per sample"
    )
    print(f"  before: {loads[0]}\n  after:  {loads[1]}")
    header = (
        f"  {'case':>8} {'kernel':>7} {'loop':>6} {'tables':>6} {'rest':>5} "
        f"{'steps mean/med/max':>18} {'rej':>5} {'us/step':>7} {'x paper':>7} "
        f"{'numpy':>7} {'numpy/kernel':>12} {'failed k/np':>11}"
    )
    print(header)
    print("  " + "-" * (len(header) - 2))
    out = {}
    paper = per_sample(runs["paper"]["kernel"], n) if "paper" in runs else None
    for case, sides in runs.items():
        k = sides["kernel"]
        cpu, loop, tables = (per_sample(k, n, key) for key in ("cpu", "loop", "tables"))
        steps, rejected = k[-1]["steps"], k[-1]["rejected"]
        per_step = median([r["loop"] / r["steps"].sum() for r in k])
        numpy = per_sample(sides["numpy"], n)
        ratio = f"{cpu / paper:7.2f}" if paper else f"{'':7}"
        failed = f"{k[-1]['failed']}/{sides['numpy'][-1]['failed'] if numpy else '-'}"
        numpy_text = f"{numpy * 1e3:>7.2f} {numpy / cpu:>12.2f}" if numpy else f"{'-':>7} {'-':>12}"
        print(
            f"  {case:>8} {cpu * 1e3:>7.3f} {loop * 1e3:>6.3f} {tables * 1e3:>6.3f} "
            f"{(cpu - loop - tables) * 1e3:>5.2f} "
            f"{f'{steps.mean():.0f}/{np.median(steps):.0f}/{steps.max():.0f}':>18} "
            f"{rejected.mean():>5.0f} {per_step * 1e6:>7.2f} {ratio} "
            f"{numpy_text} {failed:>11}"
        )
        ds = k[-1]["ds"]
        kept[case, n] = {"kernel": ds, "numpy": sides["numpy"][-1]["outputs"] if numpy else None}
        out[case] = {"kernel": cpu, "numpy": numpy}
    print(
        "  kernel: simulate in this process (loop: the compiled integrate_batch; tables: the "
        "mud column and heave tabulated; rest: batch, checks, dataset); numpy: the baseline's "
        "simulate in its process; steps, rej: accepted and rejected steps per sample; us/step: "
        "the loop's CPU per accepted step"
    )
    for case in runs:
        numpy = kept[case, n]["numpy"]
        if numpy is not None:
            ds = kept[case, n]["kernel"]
            ok = (ds["status"].values.astype(str) == "ok") & (numpy["status"] == "ok")
            print(
                f"  {case}: |kernel - numpy| on {int(ok.sum())} samples: "
                f"{largest_differences(ds, numpy, ok, COMPARED)}"
            )
    return out


def print_references(args, kept, summary) -> None:
    n = min(args.samples)
    print(
        f"\nper-sample solve_ivp references (DOP853, rtol 1e-9, scalar Python; discharge "
        f"time included for the paper) on the first {args.reference} samples of n = {n}; "
        f"CPU per sample, median"
    )
    print(f"  before: {load()}")
    header = (
        f"  {'case':>8} {'reference s':>11} {'ref/kernel':>10} {'ok':>4}  "
        "largest |kernel - reference|"
    )
    print(header)
    print("  " + "-" * (len(header) - 2))
    rows = []
    for case in args.cases:
        ds = kept[case, n]["kernel"]
        numpy = kept[case, n]["numpy"]
        names = CASES[case][0]
        costs, refs = [], []
        for i in range(min(args.reference, n)):
            sample = {k: float(ds[k].values[i]) for k in names}
            start = time.process_time()
            refs.append(reference_call(case, sample, args.dat_model))
            costs.append(time.process_time() - start)
        count = len(refs)
        ref_ok = np.array([r["status"] == "ok" for r in refs])
        ok = ref_ok & (ds["status"].values[:count].astype(str) == "ok")
        ref_out = {m: np.array([r.get(m, np.nan) for r in refs]) for m in COMPARED}
        ref_out = {m: v for m, v in ref_out.items() if np.isfinite(v).any()}
        kernel_out = {m: ds[m].values[:count] for m in COMPARED if m in ds}
        cost = median(costs)
        kernel_cost = summary[n][case]["kernel"]
        print(
            f"  {case:>8} {cost:>11.3f} {cost / kernel_cost:>10.0f} {int(ok.sum()):>4}  "
            f"{largest_differences(kernel_out, ref_out, ok, COMPARED)}"
        )
        rows.append((case, numpy, ref_out, ok, count))
    for case, numpy, ref_out, ok, count in rows:
        if numpy is not None:
            ok = ok & (numpy["status"][:count] == "ok")
            numpy_out = {m: v[:count] for m, v in numpy.items() if m != "status"}
            print(
                f"  {case}: |numpy - reference|: "
                f"{largest_differences(numpy_out, ref_out, ok, COMPARED)}"
            )
    print(f"  after: {load()}")


def print_targets(summary) -> None:
    print("\nissue-18 targets, as measured in this run (CPU per sample, medians):")
    for n, cases in summary.items():
        if "paper" in cases and "fb_valve" in cases:
            ratio = cases["fb_valve"]["kernel"] / cases["paper"]["kernel"]
            print(
                f"  n = {n}: fb_valve / paper, both kernel: {ratio:.2f} (target <= 1.5: "
                f"{'met' if ratio <= 1.5 else 'missed'})"
            )
        if "paper" in cases and cases["paper"]["numpy"]:
            ratio = cases["paper"]["numpy"] / cases["paper"]["kernel"]
            print(
                f"  n = {n}: numpy paper / kernel paper: {ratio:.2f} (target >= 4: "
                f"{'met' if ratio >= 4 else 'missed'})"
            )
        for case in ("fb", "fb_valve"):
            if case in cases and cases[case]["numpy"]:
                print(
                    f"  n = {n}: numpy {case} / kernel {case}: "
                    f"{cases[case]['numpy'] / cases[case]['kernel']:.1f}"
                )
    print(f"  {load()}")


if __name__ == "__main__":
    raise SystemExit(main())
