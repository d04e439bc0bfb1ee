"""Cost of irregular (sea-state) heave against the regular sinusoid through the compiled
kernel, beside the numpy solver it replaced and a per-sample ``solve_ivp`` loop, with the
kernel's compile time apart (issues 13 and 18).

Cases, one ``simulate`` call on a batch of ``--samples`` each, base geometry:

- ``regular 30 s``: the sinusoid, a random phase per sample (the default model);
- ``irregular 30 s`` and ``irregular 90 s``: JONSWAP x beam-drillship RAO, N = 256
  components, Hs 2 m, Tp 12 s, one seed per sample (the shipped operability study's runs
  are the 90 s ones);

for two formulations: ``paper`` (mud forces off: the spec's operability fallback) and
``fb_valve`` (force balance with the anti-recoil valve and the default mud forces: what
``studies/operability.toml`` runs). It prints:

1. the compile cost (unless ``--no-compile``; ``_common.compile_times``);
2. per case the median over ``--repeats`` of the CPU time per sample (one thread), split
   into the compiled loop, the tabulation (mud column, and the 256-component heave tabulated
   once per sample at 0.1 s) and the rest (drawing the components, batch, dataset), the
   accepted and rejected steps per sample and per simulated second, and the ratios
   irregular 90 s / regular 30 s (target of issue 18: <= 4) and irregular 30 s / regular
   30 s (the irregularity alone); the numpy solver of ``--baseline`` on the same samples for
   the ``--baseline-cases`` (a child process, its calls interleaved with the kernel's);
3. the time of drawing the components alone;
4. the per-sample solve_ivp reference of the paper formulation
   (``tests/support/reference_model.py``, rtol 1e-9, its own sum of the components the
   kernel was given) on ``--reference`` samples of the paper cases: CPU per sample, ratio to
   the kernel, largest difference (the force-balance reference has regular heave only);
5. the operability study projected from the fb_valve irregular 90 s cost: 22 800 runs on 2
   cores (target <= 3 min; the study itself: ``study_throughput.py --study
   studies/operability.toml``).

Usage (a default run took 1 minute on 2 shared cores; the numpy solver on the fb_valve
cases adds about 0.5 s (regular 30 s) and 1 s (irregular 90 s) per sample and repeat)::

    python benchmarks/sea_state_throughput.py
    python benchmarks/sea_state_throughput.py --samples 400 --repeats 5 --baseline ff591ea \\
        --baseline-cases paper_regular_30 paper_irregular_90 fb_valve_regular_30

The figures measured with it, and their load: docs/sea_states.md §4 ("Cost").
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

RAO = "generic_drillship_beam"
NO_MUD = {"mud_friction_sign": 0.0, "frontal_force_sign": 0.0}
FORMULATIONS = {
    "paper": NO_MUD,
    "fb_valve": {"formulation": "force_balance", "anti_recoil": True},
}
HEAVES = {  # name -> (duration, options)
    "regular_30": (30.0, {}),
    "irregular_30": (30.0, {"heave": "irregular", "rao": RAO}),
    "irregular_90": (90.0, {"heave": "irregular", "rao": RAO}),
}
CASES = {
    f"{f}_{h}": (f, h, dict(FORMULATIONS[f], duration=d, **o))
    for f in FORMULATIONS
    for h, (d, o) in HEAVES.items()
}
OPERABILITY_RUNS = 57 * 400
COMPARED = {
    "max_clearance": "m",
    "min_clearance": "m",
    "max_piston_displacement": "m",
    "max_lmrp_velocity": "m/s",
    "time_of_max_clearance": "s",
    "time_of_min_clearance": "s",
}


def samples_of(case: str, n: int, seed: int) -> dict:
    if "irregular" in case:
        return {
            "significant_wave_height": np.full(n, 2.0),
            "peak_period": np.full(n, 12.0),
            "wave_seed": np.arange(n, dtype=float),
        }
    return {"phase_deg": np.random.default_rng(seed).uniform(0.0, 360.0, n)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--samples", type=int, default=256, help="batch size (default 256)")
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per case (median)")
    parser.add_argument(
        "--formulations", nargs="+", default=list(FORMULATIONS), choices=list(FORMULATIONS)
    )
    add_baseline_arguments(parser)
    parser.add_argument(
        "--baseline-cases",
        nargs="+",
        default=["paper_regular_30", "paper_irregular_90"],
        choices=list(CASES),
        help="cases the numpy solver runs too (default: the paper's regular 30 s and "
        "irregular 90 s; fb_valve_irregular_90 costs it about 1 s per sample)",
    )
    parser.add_argument(
        "--reference",
        type=int,
        default=2,
        help="samples per paper case solved by the solve_ivp reference (0: none)",
    )
    parser.add_argument("--seed", type=int, default=13)
    parser.add_argument("--no-compile", action="store_true", help="skip the compile time")
    args = parser.parse_args(argv)
    n = args.samples
    cases = [c for c in CASES if CASES[c][0] in args.formulations]
    baseline_cases = [] if args.no_baseline else [c for c in args.baseline_cases if c in cases]
    print(f"recoil_uq from {Path(recoil_uq.__file__).parent}; {load()}")
    if not args.no_compile:
        print_compile_times(compile_times())
        print()
    runs = {case: {"kernel": [], "numpy": []} for case in cases}
    last = {}
    with (
        baseline_tree(args.baseline if baseline_cases else None) as tree,
        tempfile.TemporaryDirectory(prefix="recoil_uq_sea_bench_") as tmp,
        KernelProbe() as probe,
    ):
        baseline = Baseline(tree, Path(tmp)) if tree else None
        if baseline:
            print(f"baseline: {Path(baseline.file).parent} (numpy solver, child process)")
        try:
            batches = {case: samples_of(case, n, args.seed) for case in cases}
            for case in cases:  # warm-up
                few = {k: v[:2] for k, v in batches[case].items()}
                recoil_uq.simulate(few, **CASES[case][2])
                if case in baseline_cases:
                    baseline.simulate(few, CASES[case][2])
            before = load()
            for _ in range(args.repeats):
                for case in cases:
                    options = CASES[case][2]
                    run = probe.simulate(batches[case], options)
                    last[case] = run.pop("ds")
                    runs[case]["kernel"].append(run)
                    if case in baseline_cases:
                        runs[case]["numpy"].append(
                            baseline.simulate(batches[case], options, metrics=COMPARED)
                        )
            after = load()
        finally:
            if baseline:
                baseline.close()
    costs = print_cases(args, cases, runs, last, before, after)
    draw_cost(args)
    if args.reference:
        print_reference(args, cases, last, costs)
    print_targets(args, costs)
    return 0


def print_cases(args, cases, runs, last, before, after) -> dict:
    n = args.samples
    print(
        f"\nbatch of {n} samples, base geometry; median of {args.repeats} interleaved repeats, "
        f"CPU ms per sample\n  before: {before}\n  after:  {after}"
    )
    header = (
        f"  {'case':>21} {'kernel':>7} {'loop':>7} {'tables':>6} {'rest':>5} "
        f"{'steps mean/max':>14} {'rej':>4} {'steps/s':>7} {'x reg 30':>8} "
        f"{'numpy':>8} {'numpy/kernel':>12} {'failed':>6}"
    )
    print(header)
    print("  " + "-" * (len(header) - 2))
    costs = {}
    for case in cases:
        formulation, _, options = CASES[case]
        k = runs[case]["kernel"]
        cpu, loop, tables = (per_sample(k, n, key) for key in ("cpu", "loop", "tables"))
        steps, rejected = k[-1]["steps"], k[-1]["rejected"]
        numpy = per_sample(runs[case]["numpy"], n)
        costs[case] = {"kernel": cpu, "numpy": numpy, "loop": loop, "tables": tables}
        regular = costs.get(f"{formulation}_regular_30", {}).get("kernel")
        numpy_text = f"{numpy * 1e3:>8.2f} {numpy / cpu:>12.2f}" if numpy else f"{'-':>8} {'-':>12}"
        print(
            f"  {case:>21} {cpu * 1e3:>7.3f} {loop * 1e3:>7.3f} {tables * 1e3:>6.3f} "
            f"{(cpu - loop - tables) * 1e3:>5.2f} "
            f"{f'{steps.mean():.0f}/{steps.max():.0f}':>14} {rejected.mean():>4.0f} "
            f"{steps.mean() / options['duration']:>7.1f} "
            f"{cpu / regular if regular else float('nan'):>8.2f} {numpy_text} "
            f"{k[-1]['failed']:>6}"
        )
    print(
        "  loop: the compiled integrate_batch; tables: the mud column and the heave tabulated; "
        "rest: drawing the components, batch, dataset; steps/s: accepted steps per simulated "
        "second; x reg 30: the case's cost over its formulation's regular 30 s one"
    )
    for case in cases:
        if runs[case]["numpy"]:
            numpy = runs[case]["numpy"][-1]["outputs"]
            ds = last[case]
            ok = (ds["status"].values.astype(str) == "ok") & (numpy["status"] == "ok")
            print(
                f"  {case}: |kernel - numpy| on {int(ok.sum())} samples: "
                f"{largest_differences(ds, numpy, ok, COMPARED)}"
            )
    return costs


def draw_cost(args) -> None:
    from recoil_uq.model.options import SolverOptions
    from recoil_uq.model.physics.realisation import heave_components

    options = SolverOptions(heave="irregular", rao=RAO)
    times = []
    for _ in range(args.repeats):
        start = time.process_time()
        heave_components(
            wave_seed=np.arange(args.samples, dtype=float),
            significant_wave_height=2.0,
            peak_period=12.0,
            peak_enhancement=3.3,
            rao=options.rao,
        )
        times.append(time.process_time() - start)
    print(
        f"  drawing 256 components per sample alone (part of 'rest'): "
        f"{median(times) / args.samples * 1e3:.3f} ms per sample"
    )


def print_reference(args, cases, last, costs) -> None:
    from reference_model import reference_solve

    print(
        f"\nper-sample solve_ivp reference (paper formulation, DOP853 rtol 1e-9, no discharge "
        f"time) on the first {min(args.reference, args.samples)} samples; CPU per sample\n"
        f"  before: {load()}"
    )
    count = min(args.reference, args.samples)
    for case in cases:
        formulation, _, options = CASES[case]
        if formulation != "paper":
            continue
        few = {k: v[:count] for k, v in samples_of(case, args.samples, args.seed).items()}
        ds = recoil_uq.simulate(few, keep_heave_components="irregular" in case, **options)
        spent, refs = [], []
        for i in range(count):
            extra = {}
            if "irregular" in case:
                w, c, psi = (
                    ds[name].values[i]
                    for name in ("component_frequency", "component_amplitude", "component_phase")
                )
                t_d = float(ds["disconnect_time"].values[i])
                extra["heave_sum"] = (w, c, psi + w * t_d)
            else:
                extra["phase_deg"] = float(ds["phase_deg"].values[i])
            start = time.process_time()
            refs.append(
                reference_solve(
                    duration=options["duration"], compute_discharge_time=False, **NO_MUD, **extra
                )
            )
            spent.append(time.process_time() - start)
        ok = np.array([r["status"] == "ok" for r in refs]) & (
            ds["status"].values.astype(str) == "ok"
        )
        ref_out = {m: np.array([r.get(m, np.nan) for r in refs]) for m in COMPARED}
        cost = median(spent)
        print(
            f"  {case:>21}: reference {cost:.2f} s per sample = {cost / costs[case]['kernel']:.0f}"
            f" x the kernel; largest |kernel - reference| on {int(ok.sum())}: "
            f"{largest_differences(ds, ref_out, ok, COMPARED)}"
        )
    if "fb_valve" in args.formulations:
        print(
            "  (fb_valve: the force-balance reference, tests/support/engineering_reference.py, "
            "has regular heave only; see solver_throughput.py)"
        )
    print(f"  after: {load()}")


def print_targets(args, costs) -> None:
    print("\nissue-18 targets, as measured in this run (CPU per sample, medians):")
    for formulation in args.formulations:
        regular = costs.get(f"{formulation}_regular_30")
        irregular = costs.get(f"{formulation}_irregular_90")
        if regular and irregular:
            ratio = irregular["kernel"] / regular["kernel"]
            print(
                f"  {formulation}: irregular 90 s / regular 30 s = {ratio:.2f} (target <= 4: "
                f"{'met' if ratio <= 4 else 'missed'}; 3 is the longer window alone); loop "
                f"alone {irregular['loop'] / regular['loop']:.2f}, tabulation "
                f"{irregular['tables'] * 1e3:.2f} ms of {irregular['kernel'] * 1e3:.2f} ms"
            )
    valve = costs.get("fb_valve_irregular_90")
    if valve:
        minutes = OPERABILITY_RUNS * valve["kernel"] / 2 / 60
        print(
            f"  operability study ({OPERABILITY_RUNS} fb_valve runs of 90 s) projected on 2 "
            f"cores from the per-sample CPU: {minutes:.1f} min (target <= 3; without the "
            "study's sampling, chunk files and analysis)"
        )
    print(f"  {load()}")


if __name__ == "__main__":
    raise SystemExit(main())
