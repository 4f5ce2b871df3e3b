"""Benchmark: reverse-mode gradient of the 95 % ellipse area (100 draws, one cant cell) against
the forward batched call: time and peak memory, each measured in a fresh process.

    python benchmarks/bench_gradient.py
"""

import json
import resource
import subprocess
import sys
import time

MODES = ("forward", "gradient")


def run(mode, draws=100, rtol=3e-5):
    import jax
    import jax.numpy as jnp

    import rocketjax as rj
    from rocketjax import batch, gradients, paper, sampling

    mission = paper.paper_mission()
    distribution = sampling.paper_distribution()
    sample = sampling.draw(jax.random.key(0), draws, distribution)
    options = batch.BatchOptions(
        solver=rj.SolverOptions(rtol=rtol, atol=rtol, max_steps=50_000),
        block_size=draws,
        progress=False,
    )

    def area(cant_deg):
        return gradients.dispersion_statistics(
            mission, jnp.radians(cant_deg), sample, distribution, options
        )["area"]

    fn = jax.jit(area if mode == "forward" else jax.grad(area))
    cant = jnp.array([0.5, 0.1])
    start = time.perf_counter()
    jax.block_until_ready(fn(cant))
    first = time.perf_counter() - start
    times = []
    for _ in range(3):
        start = time.perf_counter()
        jax.block_until_ready(fn(cant))
        times.append(time.perf_counter() - start)
    times.sort()
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "mode": mode,
        "draws": draws,
        "rtol": rtol,
        "first_call_s": first,
        "warm_s": times[1],
        "peak_rss_mib": peak_mib,
    }


def main():
    if len(sys.argv) > 1 and sys.argv[1] in MODES:
        print(json.dumps(run(sys.argv[1])))
        return
    results = {}
    for mode in MODES:
        out = subprocess.run(
            [sys.executable, __file__, mode], capture_output=True, text=True, check=True
        )
        results[mode] = json.loads(out.stdout.strip().splitlines()[-1])
        print(json.dumps(results[mode]), flush=True)
    ratio = {
        "time_ratio": results["gradient"]["warm_s"] / results["forward"]["warm_s"],
        "peak_memory_ratio": results["gradient"]["peak_rss_mib"]
        / results["forward"]["peak_rss_mib"],
    }
    print(json.dumps(ratio))


if __name__ == "__main__":
    main()
