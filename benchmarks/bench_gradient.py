"""Benchmark: reverse-mode gradient of the 95 % ellipse area (100 draws, one cant cell) against
the forward batched call: time and peak memory, each measured in a fresh process.

    python benchmarks/bench_gradient.py            # all cores
    python benchmarks/bench_gradient.py --pinned   # and again pinned to one core (taskset -c 0)

Each of forward / gradient runs with the default spin sampling (141 dense samples per burn, as
the sweep tables need) and with ``spin_samples=0`` (release points only: all the area needs).
"""

import json
import resource
import shutil
import subprocess
import sys
import time

MODES = ("forward", "gradient")
SPIN_SAMPLES = (141, 0)


def run(mode, spin_samples, draws=100, rtol=3e-5):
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
        spin_samples=spin_samples,
        progress=False,
    )

    def area(cant_deg):
        return gradients.dispersion_statistics(
            mission, jnp.radians(cant_deg), sample, distribution, options
        )["area"]

    fn = jax.jit(area if mode == "forward" else jax.grad(area))
    cant = jnp.array([0.5, 0.1])
    start = time.perf_counter()
    # XLA's buffer plan of the compiled call: the run-time memory of the computation itself
    # (the process's peak RSS below also holds the compiler's own peak)
    memory = fn.lower(cant).compile().memory_analysis()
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
        "spin_samples": spin_samples,
        "draws": draws,
        "rtol": rtol,
        "first_call_s": first,
        "warm_s": times[1],
        "peak_rss_mib": peak_mib,
        "xla_temp_mib": memory.temp_size_in_bytes / 2**20,
    }


def measure(prefix, label):
    results = {}
    for spin in SPIN_SAMPLES:
        for mode in MODES:
            out = subprocess.run(
                [*prefix, sys.executable, __file__, mode, str(spin)],
                capture_output=True,
                text=True,
                check=True,
            )
            results[mode, spin] = json.loads(out.stdout.strip().splitlines()[-1])
            print(json.dumps({"cores": label, **results[mode, spin]}), flush=True)

    def ratio(gradient, forward):
        return {
            "cores": label,
            "gradient": f"spin_samples={gradient[1]}",
            "forward": f"spin_samples={forward[1]}",
            "time_ratio": results[gradient]["warm_s"] / results[forward]["warm_s"],
            "peak_memory_ratio": results[gradient]["peak_rss_mib"]
            / results[forward]["peak_rss_mib"],
            "xla_temp_memory_ratio": results[gradient]["xla_temp_mib"]
            / results[forward]["xla_temp_mib"],
        }

    for spin in SPIN_SAMPLES:
        print(json.dumps(ratio(("gradient", spin), ("forward", spin))))
    print(json.dumps(ratio(("gradient", 0), ("forward", 141))))


def main():
    if len(sys.argv) > 2 and sys.argv[1] in MODES:
        print(json.dumps(run(sys.argv[1], int(sys.argv[2]))))
        return
    measure([], "all cores")
    if "--pinned" in sys.argv:
        if not shutil.which("taskset"):
            raise SystemExit("--pinned needs taskset (Linux util-linux)")
        measure(["taskset", "-c", "0"], "pinned to core 0")


if __name__ == "__main__":
    main()
