"""Time one ping of the measurement model: log_likelihood_ratio + BackgroundEstimator.update.

Usage: ``python benchmarks/bench_measurement.py [--pings N] [--beams B] [--bins N]``.
Reports p50, p99 and max (µs) of each step and of the pair, for the prototype sonar
(9 beams x 219 bins) by default. The results are checked before they are timed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fewbeam.measurement import (
    BackgroundEstimator,
    MeasurementModel,
    draw_levels,
    log_likelihood_ratio,
)


def _percentiles(samples_s: list[float]) -> str:
    us = np.asarray(samples_s) * 1e6
    return (
        f"p50 {np.percentile(us, 50):7.1f}  p99 {np.percentile(us, 99):7.1f}  max {us.max():7.1f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pings", type=int, default=2000)
    parser.add_argument("--beams", type=int, default=9)
    parser.add_argument("--bins", type=int, default=219)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    shape = (args.beams, args.bins)
    background = 60.0 + 20.0 * np.exp(-np.arange(args.bins) / 40.0) * np.ones((args.beams, 1))
    pings = [draw_levels(background, rng) for _ in range(64)]
    for z in pings[::4]:
        z[rng.uniform(size=shape) < 0.02] = np.nan
    model = MeasurementModel(sensitivity_db=7.0, saturation_db=100.0)
    est = BackgroundEstimator(*shape)

    # Check before timing: the estimate converges and the LLR has the expected sign.
    for n in range(300):
        est.update(pings[n % len(pings)], 0.1 * n)
    err = float(np.nanmean(est.background_db - background))
    res = log_likelihood_ratio(draw_levels(background, rng), est.background_db, model)
    if not (est.ready and abs(err) < 1.0 and res.llr.mean() < 0.0):
        raise SystemExit(
            f"check failed: ready={est.ready}, bias={err:.2f} dB, llr={res.llr.mean()}"
        )

    t_llr, t_upd, t_both = [], [], []
    t_s = 30.0
    for n in range(args.pings):
        z = pings[n % len(pings)]
        t_s += 0.1
        t0 = time.perf_counter()
        res = log_likelihood_ratio(z, est.background_db, model)
        t1 = time.perf_counter()
        est.update(z, t_s, exclude=~res.valid)
        t2 = time.perf_counter()
        t_llr.append(t1 - t0)
        t_upd.append(t2 - t1)
        t_both.append(t2 - t0)
    print(f"measurement, {args.beams} beams x {args.bins} bins, {args.pings} pings (µs)")
    print(f"  log_likelihood_ratio         {_percentiles(t_llr)}")
    print(f"  BackgroundEstimator.update   {_percentiles(t_upd)}")
    print(f"  both                         {_percentiles(t_both)}")


if __name__ == "__main__":
    main()
