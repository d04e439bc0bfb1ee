"""Cost of irregular (sea-state) heave against the regular sinusoid (issue 13).

Measured side by side in one process on this machine, per sample of one ``simulate`` call
on a batch (median of ``--repeats`` calls):

- regular heave, 30 s (the default model);
- irregular heave, 90 s, N = 256 components, JONSWAP x beam-drillship RAO, Hs 2 m, Tp 12 s,
  one seed per sample (the shipped operability study's runs);
- the share of the irregular call spent in the heave sum (the complex rotation and the two
  row sums per half step, timed alone on the same batch) and in drawing the components.

Target of the issue: irregular 90 s <= 6x regular 30 s per core (3x is the window), and
the operability study (57 cells x 400 runs of 90 s) in <= 3 min on 2 cores. The shipped
``studies/operability.toml`` runs the force balance with the anti-recoil valve: its cost is
printed too (``--force-balance``).

Usage (from the repository root, so that its package is imported):
``PYTHONPATH=. python benchmarks/sea_state_throughput.py [--samples 256] [--repeats 3]
[--force-balance]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import recoil_uq
from recoil_uq.model.heave import IrregularHeave
from recoil_uq.model.options import SolverOptions
from recoil_uq.model.physics.realisation import heave_components

SEA = dict(rao="generic_drillship_beam", mud_friction_sign=0.0, frontal_force_sign=0.0)
OPERABILITY_RUNS = 57 * 400


def timed(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--force-balance",
        action="store_true",
        help="also time the force balance with the anti-recoil valve",
    )
    args = parser.parse_args(argv)
    n = args.samples
    rng = np.random.default_rng(13)
    regular = {"phase_deg": rng.uniform(0, 360, n)}
    irregular = {
        "significant_wave_height": np.full(n, 2.0),
        "peak_period": np.full(n, 12.0),
        "wave_seed": np.arange(n, dtype=float),
    }
    recoil_uq.simulate(
        {k: v[:2] for k, v in irregular.items()}, heave="irregular", **SEA
    )  # warm-up

    t_regular = (
        timed(
            lambda: recoil_uq.simulate(regular, **{k: SEA[k] for k in SEA if k != "rao"}),
            args.repeats,
        )
        / n
    )
    t_irregular = (
        timed(lambda: recoil_uq.simulate(irregular, heave="irregular", **SEA), args.repeats) / n
    )

    options = SolverOptions(heave="irregular", rao=SEA["rao"])
    draw = lambda: heave_components(  # noqa: E731
        wave_seed=irregular["wave_seed"],  # noqa: E731
        significant_wave_height=2.0,
        peak_period=12.0,
        peak_enhancement=3.3,
        rao=options.rao,
    )
    t_draw = timed(draw, args.repeats) / n
    heave = IrregularHeave(draw(), np.zeros(n))
    half_steps = 2 * options.steps + 1

    def heave_sum():
        steps = heave.steps(0.5 * options.step)
        for _ in range(half_steps):
            next(steps)

    t_sum = timed(heave_sum, args.repeats) / n

    print(f"batch of {n} samples, median of {args.repeats} calls, per sample:")
    print(f"  regular   30 s            {t_regular * 1e3:8.3f} ms")
    print(
        f"  irregular 90 s, N = 256   {t_irregular * 1e3:8.3f} ms   "
        f"ratio {t_irregular / t_regular:5.2f} (target <= 6; window alone 3)"
    )
    print(
        f"    heave sum ({half_steps} half steps)  {t_sum * 1e3:8.3f} ms   "
        f"{t_sum / t_irregular:6.1%} of the irregular run"
    )
    print(f"    component draw          {t_draw * 1e3:8.3f} ms   {t_draw / t_irregular:6.1%}")
    print(
        f"    rest (riser, mud, extremes) {(t_irregular - t_sum - t_draw) / t_regular / 3:5.2f}"
        " x the regular cost per simulated second"
    )
    minutes = OPERABILITY_RUNS * t_irregular / 2 / 60
    print(
        f"  operability study ({OPERABILITY_RUNS} runs of 90 s) on 2 cores: "
        f"{minutes:.1f} min (target <= 3)"
    )
    if args.force_balance:
        engineering = dict(formulation="force_balance", anti_recoil=True, rao=SEA["rao"])
        t_fb_regular = (
            timed(
                lambda: recoil_uq.simulate(
                    regular, **{k: v for k, v in engineering.items() if k != "rao"}
                ),
                args.repeats,
            )
            / n
        )
        t_fb = (
            timed(
                lambda: recoil_uq.simulate(irregular, heave="irregular", **engineering),
                args.repeats,
            )
            / n
        )
        print(
            f"  force balance + anti-recoil valve: regular 30 s {t_fb_regular * 1e3:8.3f} ms, "
            f"irregular 90 s {t_fb * 1e3:8.3f} ms (ratio {t_fb / t_fb_regular:5.2f}); "
            f"operability study {OPERABILITY_RUNS * t_fb / 2 / 60:.1f} min on 2 cores"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
