"""Benchmark: the paper's 3,600-trajectory grid (100 draws x 6 x 6 cant cells, Tsit5 3e-5, the
CLI's default) with the current code and with an earlier commit, measured in one run.

The baseline's ``rocketjax`` package is extracted with ``git archive`` into
``build/baseline-<commit>/`` (ignored) and imported from there in its own processes; the current
code runs from the working tree. Processes alternate (baseline, current, baseline, current, ...)
so that drift of a shared machine hits both alike. Each process compiles once and times
``--repeats`` warm calls; the script prints every process's times, the medians, and the largest
release-point difference between the two codes (the same draws).

    python benchmarks/bench_vs_baseline.py --baseline 7eca0ad
    python benchmarks/bench_vs_baseline.py --baseline 7eca0ad --rounds 1 --quick   # smoke run
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The old engine: run_batch(mission, cants, phi, theta, options) with sampling.draw.
BASELINE = """
from rocketjax import batch, paper, sampling
mission = paper.paper_mission()
dist = sampling.paper_distribution()
phi, theta = sampling.misalignment_angles(sampling.draw(jax.random.key(0), DRAWS, dist), dist)
options = batch.BatchOptions(solver=rj.SolverOptions(rtol=3e-5, atol=3e-5, max_steps=50_000),
                             progress=False)
solve = lambda: batch.run_batch(mission, cants, phi, theta, options)
"""

# The general engine: draws and cells as Assignments.
CURRENT = """
from rocketjax.montecarlo import batch
from rocketjax.montecarlo.distributions import ThrustMisalignment
from rocketjax.studies.paper import rocket as paper
mission = paper.paper_mission()
dist = ThrustMisalignment(angle_std=[math.radians(0.1)] * 2)
phi, theta = dist.angles(dist.standard(jax.random.key(0), DRAWS))
options = batch.BatchOptions(solver=rj.SolverOptions(rtol=3e-5, atol=3e-5, max_steps=50_000),
                             progress=False)
draws = batch.misalignment_draws(mission, phi, theta)
grid = batch.cant_grid(mission, cants)
solve = lambda: batch.run_batch(mission, draws, grid, options)
"""

WORKER = """
import json, math, os, sys, time
import jax
jax.config.update("jax_num_cpu_devices", os.cpu_count() or 1)
import jax.numpy as jnp, numpy as np
import rocketjax as rj
DRAWS = {draws}
GRID = {grid}
cants = jnp.radians(jnp.asarray([[a, b] for a in GRID for b in GRID], dtype=float))
{setup}
def timed():
    start = time.perf_counter()
    out = jax.block_until_ready(solve())
    return out, time.perf_counter() - start
out, first = timed()
warm = []
for _ in range({repeats}):
    out, seconds = timed()
    warm.append(seconds)
np.save(sys.argv[1], np.asarray(out.release_position))
print(json.dumps({{"rocketjax": rj.__file__, "first_s": first, "warm_s": warm,
                   "success": bool(np.asarray(out.success).all())}}))
"""


def extract(commit: str) -> Path:
    folder = ROOT / "build" / f"baseline-{commit}"
    if not (folder / "rocketjax" / "__init__.py").is_file():
        folder.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(
            ["git", "archive", commit, "rocketjax"], cwd=ROOT, capture_output=True, check=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def run_worker(setup, path_entry, draws, grid, repeats, out_file):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(path_entry), env.get("PYTHONPATH", "")])
    code = WORKER.format(draws=draws, grid=grid, setup=setup, repeats=repeats)
    result = subprocess.run(
        [sys.executable, "-c", code, str(out_file)],
        capture_output=True,
        text=True,
        env=env,
        cwd=path_entry,  # python -c puts the working folder first on sys.path
        check=True,
    )
    return json.loads(result.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", required=True, help="commit to compare against")
    parser.add_argument("--rounds", type=int, default=3, help="processes per variant (3)")
    parser.add_argument("--repeats", type=int, default=3, help="warm calls per process (3)")
    parser.add_argument("--quick", action="store_true", help="10 draws, 2x2 cells")
    args = parser.parse_args()
    draws, grid = (10, [0.0, 0.5]) if args.quick else (100, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    baseline_root = extract(args.baseline)
    runs = {"baseline": [], "current": []}
    with tempfile.TemporaryDirectory() as tmp:
        files = {}
        for round_ in range(args.rounds):
            for name, setup, entry in (
                ("baseline", BASELINE, baseline_root),
                ("current", CURRENT, ROOT),
            ):
                files[name] = Path(tmp) / f"{name}.npy"
                row = run_worker(setup, entry, draws, grid, args.repeats, files[name])
                row["round"] = round_
                runs[name].append(row)
                print(json.dumps({name: row}), flush=True)
        import numpy as np

        difference = float(
            np.max(np.linalg.norm(np.load(files["current"]) - np.load(files["baseline"]), axis=-1))
        )
    summary = {
        "trajectories": draws * len(grid) ** 2,
        "baseline_commit": args.baseline,
        "median_warm_s": {
            k: statistics.median(w for r in v for w in r["warm_s"]) for k, v in runs.items()
        },
        "median_first_call_s": {
            k: statistics.median(r["first_s"] for r in v) for k, v in runs.items()
        },
        "max_release_difference_m": difference,
    }
    summary["current_over_baseline"] = (
        summary["median_warm_s"]["current"] / summary["median_warm_s"]["baseline"]
    )
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
