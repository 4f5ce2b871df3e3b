"""Benchmark: reverse-mode gradient of the 95 % ellipse area (100 draws, one cant cell) against
the forward batched call: time and peak memory, each measured in a fresh process.

    python benchmarks/bench_gradient.py              # all cores
    python benchmarks/bench_gradient.py --pinned     # and again pinned to one core (taskset -c 0)
    python benchmarks/bench_gradient.py --variants   # and the variants below
    python benchmarks/bench_gradient.py --frame body # the body-frame state formulation
    python benchmarks/bench_gradient.py --interleaved  # all modes in one process, in turn
    python benchmarks/bench_gradient.py --interleaved --batch-default  # at BatchOptions().solver

Each of forward / gradient runs with the default spin sampling (141 dense samples per burn, as
the sweep tables need) and with ``spin_samples=0`` (the release output only, no max-spin
output: all the area needs).
Memory is given twice: the process's peak RSS (which includes the compiler's own peak) and
XLA's buffer plan of the compiled call (``memory_analysis().temp_size_in_bytes``: the run-time
buffers of the computation itself).

``--variants`` (release points only, each against its own forward call): other checkpoint counts
per phase, all draws of a larger sample in one block, and forward mode (``jax.jacfwd`` over the
two cant angles with ``SolverOptions(forward_mode=True)``).
"""

import json
import os
import resource
import shutil
import subprocess
import sys
import time

MODES = ("forward", "gradient", "jacfwd")
SPIN_SAMPLES = (141, 0)
VARIANTS = (
    {"checkpoints": 32},
    {"checkpoints": 128},
    {"checkpoints": 700},
    {"checkpoints": 1500},
    {"draws": 400},
    {"draws": 1600},
    {"mode": "jacfwd"},
)


def area_function(
    draws=100, spin_samples=0, rtol=3e-5, checkpoints=None, forward_mode=False, batch_default=False
):
    """``(area(cant_deg), options)``: the 95 % ellipse area (m²) of ``draws`` misalignment draws
    of the paper rocket as a function of the two cants (deg), and its batch options: Tsit5 at
    ``rtol`` throughout, or with ``batch_default`` the batch's default solver settings
    (``BatchOptions().solver``: Bosh3 coasts, a PI controller, its rtol)."""
    import dataclasses

    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import rocketjax as rj
    from rocketjax.montecarlo import batch, gradients
    from rocketjax.montecarlo.uncertainty import default_misalignment
    from rocketjax.studies.paper import rocket as paper

    mission = paper.paper_mission()
    uncertainty = default_misalignment(2)
    sample = uncertainty.sample(jax.random.key(0), draws, mission)
    outputs = (rj.Release(), rj.MaxSpin()) if spin_samples else (rj.Release(),)
    solver = (
        batch.BatchOptions().solver if batch_default else rj.SolverOptions(rtol=rtol, atol=rtol)
    )
    options = batch.BatchOptions(
        solver=dataclasses.replace(
            solver,
            max_steps=50_000,
            checkpoints=checkpoints,
            forward_mode=forward_mode,
            frame=os.environ.get("ROCKETJAX_BENCH_FRAME", "non_rolling"),
        ),
        block_size=draws,
        burn_samples=max(spin_samples, 2),
        progress=False,
    )

    def area(cant_deg):
        rocket = mission.rocket.with_cant(jnp.radians(cant_deg))
        canted = eqx.tree_at(lambda m: m.rocket, mission, rocket)
        return gradients.dispersion_statistics(canted, uncertainty, sample, options, outputs)[
            "area"
        ]

    return area, options


def run(mode, spin_samples, draws=100, checkpoints=None, rtol=3e-5):
    import jax
    import jax.numpy as jnp

    area, options = area_function(draws, spin_samples, rtol, checkpoints, mode == "jacfwd")
    derivative = {"forward": None, "gradient": jax.grad, "jacfwd": jax.jacfwd}[mode]
    fn = jax.jit(area if derivative is None else derivative(area))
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
        "checkpoints": checkpoints,
        "rtol": rtol,
        "frame": options.solver.frame,
        "first_call_s": first,
        "warm_s": times[1],
        "peak_rss_mib": peak_mib,
        "xla_temp_mib": memory.temp_size_in_bytes / 2**20,
    }


def interleaved(calls=7, draws=100, batch_default=False):
    """Forward and derivative calls compiled in one process and then called in turn (one
    process's speed for all, which drifts between processes on a shared machine): the area
    with each adjoint's forward pass, ``jax.jacfwd`` (forward mode) and ``jax.grad``; Tsit5 3e-5,
    or with ``batch_default`` the batch's default solver settings."""
    import statistics

    import jax
    import jax.numpy as jnp

    def area_fn(forward_mode):
        return area_function(draws, forward_mode=forward_mode, batch_default=batch_default)[0]

    fns = {
        "forward, checkpointed adjoint's forward pass": jax.jit(area_fn(False)),
        "forward, ForwardMode": jax.jit(area_fn(True)),
        "jax.jacfwd over the two cants": jax.jit(jax.jacfwd(area_fn(True))),
        "jax.grad (RecursiveCheckpointAdjoint)": jax.jit(jax.grad(area_fn(False))),
    }
    cant = jnp.array([0.5, 0.1])
    first = {}
    for name, fn in fns.items():
        start = time.perf_counter()
        jax.block_until_ready(fn(cant))
        first[name] = time.perf_counter() - start
    times = {name: [] for name in fns}
    for _ in range(calls):
        for name, fn in fns.items():
            start = time.perf_counter()
            jax.block_until_ready(fn(cant))
            times[name].append(time.perf_counter() - start)
    median = {name: statistics.median(t) for name, t in times.items()}
    base = min(median[n] for n in list(fns)[:2])
    for name in fns:
        row = {"interleaved": name, "warm_median_s": median[name], "fastest_s": min(times[name])}
        row.update(first_call_s=first[name], ratio_to_faster_forward=median[name] / base)
        print(json.dumps(row), flush=True)


def child(prefix, mode, spin, draws=100, checkpoints=None):
    command = [*prefix, sys.executable, __file__, mode, str(spin), str(draws), str(checkpoints)]
    out = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def ratio(label, gradient, forward):
    return {
        "cores": label,
        "gradient": {k: gradient[k] for k in ("mode", "spin_samples", "draws", "checkpoints")},
        "forward": {k: forward[k] for k in ("spin_samples", "draws")},
        "time_ratio": gradient["warm_s"] / forward["warm_s"],
        "peak_memory_ratio": gradient["peak_rss_mib"] / forward["peak_rss_mib"],
        "xla_temp_memory_ratio": gradient["xla_temp_mib"] / forward["xla_temp_mib"],
    }


def measure(prefix, label):
    results = {}
    for spin in SPIN_SAMPLES:
        for mode in ("forward", "gradient"):
            results[mode, spin] = child(prefix, mode, spin)
            print(json.dumps({"cores": label, **results[mode, spin]}), flush=True)
    for spin in SPIN_SAMPLES:
        print(json.dumps(ratio(label, results["gradient", spin], results["forward", spin])))
    print(json.dumps(ratio(label, results["gradient", 0], results["forward", 141])))


def measure_variants():
    forward = {100: child([], "forward", 0)}
    for variant in VARIANTS:
        draws = variant.get("draws", 100)
        if draws not in forward:
            forward[draws] = child([], "forward", 0, draws)
        result = child([], variant.get("mode", "gradient"), 0, draws, variant.get("checkpoints"))
        print(json.dumps({"cores": "all cores", **result}), flush=True)
        print(json.dumps(ratio("all cores", result, forward[draws])), flush=True)


def main():
    if len(sys.argv) > 2 and sys.argv[1] in MODES:
        mode, spin, draws, checkpoints = sys.argv[1:5]
        checkpoints = None if checkpoints == "None" else int(checkpoints)
        print(json.dumps(run(mode, int(spin), int(draws), checkpoints)))
        return
    if "--interleaved" in sys.argv:
        interleaved(batch_default="--batch-default" in sys.argv)
        return
    if "--frame" in sys.argv:  # the children read it from the environment
        os.environ["ROCKETJAX_BENCH_FRAME"] = sys.argv[sys.argv.index("--frame") + 1]
    measure([], "all cores")
    if "--pinned" in sys.argv:
        if not shutil.which("taskset"):
            raise SystemExit("--pinned needs taskset (Linux util-linux)")
        measure(["taskset", "-c", "0"], "pinned to core 0")
    if "--variants" in sys.argv:
        measure_variants()


if __name__ == "__main__":
    main()
