"""Benchmark: the paper's 3,600-trajectory grid (100 draws x 6 x 6 cant cells) in one call.

Prints compile and warm run times, trajectories per second, steps per trajectory, accuracy
against a tight-tolerance reference, cost versus batch size, Kvaerno5 versus Tsit5, and the
batched call versus a Python loop over a jitted single-trajectory function.

    python benchmarks/bench_grid.py            # full (several minutes)
    python benchmarks/bench_grid.py --quick    # a smaller smoke run

Run from the repository root after ``pip install -e ".[test]"``. Timings on shared machines
drift: compare variants within one run.
"""

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

import jax

jax.config.update("jax_num_cpu_devices", os.cpu_count() or 1)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import rocketjax as rj  # noqa: E402
from rocketjax.montecarlo import batch  # noqa: E402
from rocketjax.montecarlo import statistics as dispersion  # noqa: E402
from rocketjax.montecarlo.distributions import ThrustMisalignment  # noqa: E402
from rocketjax.studies.paper import rocket as paper  # noqa: E402

GRID = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]


def machine():
    try:
        model = next(
            line.split(":", 1)[1].strip()
            for line in subprocess.run(
                ["lscpu"], capture_output=True, text=True
            ).stdout.splitlines()
            if line.startswith("Model name")
        )
    except Exception:  # noqa: BLE001
        model = platform.processor()
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "jax": jax.__version__,
        "devices": len(jax.devices()),
        "python": platform.python_version(),
    }


def problem(n_draws=100, cells=None, seed=0):
    dist = ThrustMisalignment(angle_std=[math.radians(0.1)] * 2)
    phi, theta = dist.angles(dist.standard(jax.random.key(seed), n_draws))
    cells = [[a, b] for a in GRID for b in GRID] if cells is None else cells
    return jnp.radians(jnp.asarray(cells, dtype=float)), phi, theta


def options(solver="tsit5", rtol=1e-5, block=100, max_blocks=64):
    return batch.BatchOptions(
        solver=rj.SolverOptions(solver=solver, rtol=rtol, atol=rtol, max_steps=200_000),
        block_size=block,
        max_blocks_per_call=max_blocks,
        progress=False,
    )


def default_options(block=100, max_blocks=64):
    """The batch's default solver settings (``BatchOptions().solver``), with this benchmark's
    blocks."""
    return batch.BatchOptions(block_size=block, max_blocks_per_call=max_blocks, progress=False)


def run(mission, cants, phi, theta, opts):
    """The batched solve of cant cells x misalignment draws."""
    return batch.run_batch(
        mission,
        batch.misalignment_draws(mission, phi, theta),
        batch.cant_grid(mission, cants),
        opts,
    )


def timed(fn, repeats=3):
    start = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - start
    warm = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = jax.block_until_ready(fn())
        warm.append(time.perf_counter() - start)
    return out, first, statistics.median(warm)


def areas(out):
    return np.array(
        [
            float(dispersion.confidence_ellipse(out.release_position[c, :, :2]).area)
            for c in range(out.release_position.shape[0])
        ]
    )


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    parser.add_argument(
        "--sections",
        default="grid,cold,scaling,stiff,loop",
        help="comma-separated subset of grid,cold,scaling,stiff,loop",
    )
    args = parser.parse_args()
    sections = set(args.sections.split(","))
    mission = paper.paper_mission()
    results = {"machine": machine()}
    print(json.dumps(results["machine"]))

    cells = None if not args.quick else [[0.0, 0.0], [0.5, 0.5]]
    cants, phi, theta = problem(cells=cells)
    n = cants.shape[0] * phi.shape[0]

    rows = []
    if "grid" in sections:
        print("reference: dopri8 rtol = atol = 1e-10 ...", flush=True)
        reference = run(mission, cants, phi, theta, options("dopri8", 1e-10))
        ref_area = areas(reference)
    for solver, rtol in (
        []
        if "grid" not in sections
        else [
            ("tsit5", 1e-4),
            ("tsit5", 3e-5),
            ("tsit5", 1e-5),
            ("tsit5", 1e-6),
            ("dopri8", 1e-5),
            ("dopri8", 1e-6),
        ]
    ):
        opts = options(solver, rtol)
        out, first, warm = timed(lambda opts=opts: run(mission, cants, phi, theta, opts))
        err = float(
            jnp.max(jnp.linalg.norm(out.release_position - reference.release_position, axis=-1))
        )
        area_err = float(np.max(np.abs(areas(out) / ref_area - 1)))
        steps = np.asarray(out.block_steps[:, 0])
        row = {
            "solver": solver,
            "rtol": rtol,
            "trajectories": n,
            "first_call_s": first,
            "warm_s": warm,
            "trajectories_per_s": n / warm,
            "steps_per_trajectory": {
                "min": int(steps.min()),
                "median": float(np.median(steps)),
                "max": int(steps.max()),
            },
            "max_release_error_m": err,
            "max_area_rel_error": area_err,
            "all_succeeded": bool(out.success.all()),
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    results["grid"] = rows

    # Fresh processes to the first result (imports, table loading, tracing, compile, the run
    # at the batch's default settings):
    # without the persistent compilation cache, then twice with an empty cache folder of their
    # own (the first fills it, the second loads the compiled solver from it).
    cores = os.cpu_count() or 1
    code = (
        "import time; t=time.perf_counter(); import jax; "
        f"jax.config.update('jax_num_cpu_devices', {cores}); "
        "import sys; sys.argv=['x']; sys.path.insert(0, 'benchmarks'); import bench_grid as b; "
        "from rocketjax import compilation_cache; compilation_cache.enable(); "
        "from rocketjax.studies.paper import rocket as paper; m = paper.paper_mission(); "
        f"c, p, th = b.problem(cells={cells!r}); "
        "o = jax.block_until_ready(b.run(m, c, p, th, b.default_options())); "
        "print(time.perf_counter() - t)"
    )

    def fresh(cache):
        env = dict(os.environ, ROCKETJAX_COMPILATION_CACHE=cache)
        run = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
        )
        return float(run.stdout.strip().splitlines()[-1])

    cold = {}
    if "cold" in sections:
        import tempfile

        with tempfile.TemporaryDirectory() as folder:
            cold = {
                "no_cache_s": fresh("off"),
                "empty_cache_s": fresh(folder),
                "second_process_s": fresh(folder),
            }
    results["cold_start_s"] = cold
    print(json.dumps({"fresh_process_to_first_result": cold}), flush=True)

    # Cost versus batch size (tsit5 3e-5): N draws in the spinning cell (0.5, 0.1), or
    # N/100 cells of 100 draws taken cyclically from the paper grid.
    scaling = []
    all_cells = [[a, b] for a in GRID for b in GRID]
    sizes = [1, 10, 100, 1000] if args.quick else [1, 10, 100, 1000, 3600, 10000]
    if "scaling" not in sections:
        sizes = []
    for size in sizes:
        if size <= 100:
            c, p, th = problem(size if size > 1 else 2, [[0.5, 0.1]])
            if size == 1:
                p, th = p[:1], th[:1]
        else:
            c, p, th = problem(100, [all_cells[i % 36] for i in range(size // 100)])
        opts = options("tsit5", 3e-5, block=min(100, p.shape[0]))
        _, first, warm = timed(
            lambda c=c, p=p, th=th, opts=opts: run(mission, c, p, th, opts),
            repeats=1 if size >= 3600 else 3,
        )
        count = c.shape[0] * p.shape[0]
        scaling.append(
            {
                "trajectories": count,
                "first_call_s": first,
                "warm_s": warm,
                "per_trajectory_ms": 1e3 * warm / count,
            }
        )
        print(json.dumps(scaling[-1]), flush=True)
    results["scaling"] = scaling

    # Kvaerno5 (stiff ESDIRK) vs Tsit5 at equal accuracy, on two cells x 10 draws.
    c, p, th = problem(10, [[0.0, 0.0], [0.5, 0.1]])
    ref = run(mission, c, p, th, options("dopri8", 1e-10, block=10))
    comparison = []
    stiff = [("tsit5", 3e-5), ("tsit5", 1e-5), ("kvaerno5", 3e-5), ("kvaerno5", 1e-5)]
    for solver, rtol in stiff if "stiff" in sections else []:
        opts = options(solver, rtol, block=10)
        out, first, warm = timed(lambda opts=opts: run(mission, c, p, th, opts), repeats=1)
        err = float(jnp.max(jnp.linalg.norm(out.release_position - ref.release_position, axis=-1)))
        comparison.append(
            {
                "solver": solver,
                "rtol": rtol,
                "trajectories": int(c.shape[0] * p.shape[0]),
                "first_call_s": first,
                "warm_s": warm,
                "max_release_error_m": err,
                "steps": np.asarray(out.block_steps[:, 0]).tolist(),
            }
        )
        print(json.dumps(comparison[-1]), flush=True)
    results["stiff_vs_explicit"] = comparison

    # Batched call vs a Python loop over one jitted single-trajectory solve (tsit5 3e-5).
    single_options = rj.SolverOptions(rtol=3e-5, atol=3e-5, max_steps=200_000)

    @jax.jit
    def one(phi_i, theta_i, cant):
        rocket = mission.rocket.with_cant(cant)
        for k in range(2):
            rocket = rocket.with_misalignment(k, phi_i[k], theta_i[k])
        m = rj.Mission(
            rocket=rocket, timeline=mission.timeline, launch=mission.launch, aero=mission.aero
        )
        return rj.simulate(m, jnp.array([100.0]), single_options).position_G[-1]

    if "loop" not in sections:
        if args.json:
            with open(args.json, "w") as f:
                json.dump(results, f, indent=1)
        return
    c, p, th = problem(100, [[0.5, 0.1]])
    jax.block_until_ready(one(p[0], th[0], c[0]))
    start = time.perf_counter()
    for i in range(p.shape[0]):
        jax.block_until_ready(one(p[i], th[i], c[0]))
    loop = (time.perf_counter() - start) / p.shape[0]
    _, _, warm = timed(lambda: run(mission, c, p, th, options("tsit5", 3e-5)))
    results["loop_vs_batched"] = {
        "python_loop_per_trajectory_ms": 1e3 * loop,
        "batched_per_trajectory_ms": 1e3 * warm / p.shape[0],
        "speedup": loop / (warm / p.shape[0]),
    }
    print(json.dumps(results["loop_vs_batched"]), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
