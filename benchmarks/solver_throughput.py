"""Throughput of ``recoil_uq.simulate`` against a per-sample ``solve_ivp`` reference.

Measured side by side in one run on this machine:
- the cost per sample of one ``simulate`` call on a batch of N random samples across the
  ranges of model-spec §7 (median of ``--repeats`` runs);
- the cost per sample of the independent per-sample reference (``tests/support/reference_model.py``:
  scalar Python + DOP853, rtol 1e-9, discharge time included), median over ``--reference``
  samples;
- their ratio, and the accuracy of ``simulate`` against the reference on those samples;
- beside it, in the same run, the cost per sample of the engineering formulation
  (``formulation="force_balance"``, anti-recoil valve on; model-spec-engineering) on a batch
  with the same seven factors plus random E9.1 factors, and its ratio to the paper's.

Usage: ``python benchmarks/solver_throughput.py [--samples 10000] [--repeats 3] [--reference 20]
[--time-step H] [--profile]`` (default: the solver's default step; ``--profile`` only
profiles one call of the batch).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import recoil_uq

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "support"))
from reference_model import reference_solve  # noqa: E402

METRICS = (
    "max_clearance",
    "min_clearance",
    "time_of_max_clearance",
    "time_of_min_clearance",
    "discharge_time",
)


#: The seven factors of model-spec §7 (the paper's formulation takes no others but mud_density).
PAPER_FACTORS = (
    "phase_deg",
    "water_depth",
    "heave_amplitude",
    "heave_frequency",
    "dat_stiffness_factor",
    "riser_outer_diameter",
    "riser_wall_thickness",
)
#: Force-balance factors drawn for the engineering batch (E9.1).
ENGINEERING_FACTORS = (
    "top_tension_ratio",
    "ars_delay",
    "ars_ramp_time",
    "ars_orifice_diameter",
    "mud_density",
)


def random_samples(n: int, seed: int, names=PAPER_FACTORS) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        name: rng.uniform(recoil_uq.FACTORS[name].low, recoil_uq.FACTORS[name].high, n)
        for name in names
    }


def profile(batch, options) -> int:
    """Where one simulate call spends its time: the share of the mud column, its tail and the
    extremum search, then the functions by own time."""
    profiler = cProfile.Profile()
    profiler.runcall(recoil_uq.simulate, batch, **options)
    stats = pstats.Stats(profiler)
    total = stats.total_tt
    cumulative = {
        f"{Path(f).name}:{name}": spent for (f, _, name), (_, _, _, spent, _) in stats.stats.items()
    }
    print(
        f"one simulate call of {len(next(iter(batch.values())))} samples: {total:.2f} s "
        "(under cProfile)"
    )
    for key in (
        "mud.py:rates",
        "mud.py:_wall_coefficients",
        "solver.py:_drain_tail",
        "metrics.py:add",
    ):
        print(f"  {key:26s} cumulative {cumulative[key] / total:5.1%}")
    stats.sort_stats("tottime").print_stats(12)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000, help="batch size for simulate")
    parser.add_argument("--repeats", type=int, default=3, help="timed simulate calls")
    parser.add_argument("--reference", type=int, default=20, help="samples solved by the reference")
    parser.add_argument("--dat-model", default="linear", choices=("linear", "nonlinear"))
    parser.add_argument(
        "--time-step",
        type=float,
        default=None,
        help="integration step of simulate [s] (default: the solver's default)",
    )
    parser.add_argument(
        "--profile",
        action="store_true",
        help="only profile one simulate call of the batch (cProfile, top functions)",
    )
    args = parser.parse_args(argv)
    options = dict(dat_model=args.dat_model, time_step=args.time_step)
    if args.profile:
        return profile(random_samples(args.samples, seed=1), options)

    batch = random_samples(args.samples, seed=1)
    costs = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        recoil_uq.simulate(batch, **options)
        costs.append((time.perf_counter() - start) / args.samples)
    ours = statistics.median(costs)

    engineering_batch = random_samples(
        args.samples, seed=1, names=PAPER_FACTORS + ENGINEERING_FACTORS
    )
    engineering_options = dict(options, formulation="force_balance", anti_recoil=True)
    engineering_costs = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        engineering = recoil_uq.simulate(engineering_batch, **engineering_options)
        engineering_costs.append((time.perf_counter() - start) / args.samples)
    engineering_cost = statistics.median(engineering_costs)
    unresolved = int(np.char.startswith(engineering.status.values.astype(str), "unresolved").sum())

    probe = random_samples(args.reference, seed=2)
    ds = recoil_uq.simulate(probe, **options)
    ref_costs, errors = [], {m: [] for m in METRICS}
    for i in range(args.reference):
        case = {k: float(v[i]) for k, v in probe.items()}
        start = time.perf_counter()
        ref = reference_solve(**case, dat_model=args.dat_model)
        ref_costs.append(time.perf_counter() - start)
        if ref["status"] == "ok" and ds.status[i].item() == "ok":
            for m in METRICS:
                errors[m].append(abs(ds[m][i].item() - ref[m]))
    reference = statistics.median(ref_costs)

    print(
        f"simulate, batch of {args.samples} ({args.dat_model} DAT, other options default, "
        f"time_step {ds.attrs['time_step']} s):"
    )
    print(
        f"  per sample: median {ours * 1e3:.3f} ms over {args.repeats} runs "
        f"(runs: {', '.join(f'{c * 1e3:.3f}' for c in costs)} ms)"
    )
    print(
        f"simulate, force_balance + anti_recoil, same batch size (E9.1 factors random, "
        f"{unresolved} unresolved):"
    )
    print(
        f"  per sample: median {engineering_cost * 1e3:.3f} ms over {args.repeats} runs "
        f"(runs: {', '.join(f'{c * 1e3:.3f}' for c in engineering_costs)} ms)"
    )
    print(f"ratio force_balance+ARS / paper formulation: {engineering_cost / ours:.2f}x")
    print("per-sample solve_ivp reference (DOP853, rtol 1e-9, discharge included):")
    print(f"  per sample: median {reference * 1e3:.1f} ms over {args.reference} samples")
    print(f"ratio reference / simulate: {reference / ours:.0f}x")
    compared = len(errors[METRICS[0]])
    print(f"accuracy of simulate vs the reference on {compared} samples (largest |difference|):")
    for m in METRICS:
        unit = "s" if "time" in m else "m"
        print(f"  {m:24s} {max(errors[m]) if errors[m] else float('nan'):.2e} {unit}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
