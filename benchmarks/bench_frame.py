"""Benchmark: the body-frame against the non-rolling state formulation on the paper grid.

Both formulations fly the 3,600-trajectory paper grid (100 misalignment draws x 6 x 6 cant cells,
release at 100 s) in the same process, at Dopri8 rtol = atol = 1e-10 (the reference; the two
must agree to well under 1 m) and at the batch default Tsit5 3e-5 (warm medians, steps and the
errors against the body-frame Dopri8 1e-10 reference: release points and 95 % ellipse areas).

    python benchmarks/bench_frame.py                    # full grid (many minutes)
    python benchmarks/bench_frame.py --cells 0,0 0.5,0.5 --draws 20   # a subset
    python benchmarks/bench_frame.py --no-reference --alternate 4  # timing only, interleaved
    python benchmarks/bench_frame.py --frames non_rolling --rtols 3e-5 1e-4 3e-4 \
        --reference-cache build/frame_reference.npz   # looser tolerances (reference kept)
    python benchmarks/bench_frame.py --frames non_rolling --rtols 3e-5 3e-4 --pids 0,1 0.4,0.3
                                                      # the step-size controller's coefficients
    python benchmarks/bench_frame.py --frames non_rolling --rtols 3e-5 1e-4 --pids 0.4,0.3 \
        --coast-solvers same bosh3   # the motor-off phases' own method (the batch default: bosh3)

Run from the repository root after ``pip install -e ".[test]"``.
"""

import argparse
import json
import os
import sys
import time

import jax

jax.config.update("jax_num_cpu_devices", os.cpu_count() or 1)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_grid  # noqa: E402

import rocketjax as rj  # noqa: E402
from rocketjax.io.store import fingerprint  # noqa: E402
from rocketjax.montecarlo import batch  # noqa: E402
from rocketjax.studies.paper import rocket as paper  # noqa: E402


class SavedReference:
    """A reference read back from --reference-cache: only its release points are used."""

    def __init__(self, release_position):
        self.release_position = jnp.asarray(release_position)


def options(frame, solver, rtol, pid=(0.0, 1.0), coast=None):
    return batch.BatchOptions(
        solver=rj.SolverOptions(
            solver=solver,
            rtol=rtol,
            atol=rtol,
            max_steps=200_000,
            frame=frame,
            pcoeff=pid[0],
            icoeff=pid[1],
            coast_solver=coast,
        ),
        progress=False,
    )


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cells", nargs="*", default=None, help="cant pairs 'a,b' in degrees")
    parser.add_argument("--draws", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-reference", action="store_true", help="skip the Dopri8 runs")
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    parser.add_argument(
        "--alternate",
        type=int,
        default=0,
        help="instead of the timed rows: compile every row (frames x rtols x pids), then "
        "alternate this many warm calls of each (fairer when the load changes); keys name the "
        "row ('body rtol 3e-05 pid 0,1 median_s')",
    )
    parser.add_argument("--frames", nargs="*", default=["body", "non_rolling"])
    parser.add_argument("--rtols", nargs="*", type=float, default=[3e-5], help="Tsit5 rtol = atol")
    parser.add_argument(
        "--pids",
        nargs="*",
        default=["0,1"],
        help="step-size controller coefficients 'pcoeff,icoeff' (each with every rtol)",
    )
    parser.add_argument(
        "--coast-solvers",
        nargs="*",
        default=["same"],
        help="the method of the motor-off phases ('same': Tsit5 like the burns, or 'bosh3', "
        "'dopri5', ...), each with every rtol and pid",
    )
    parser.add_argument(
        "--reference-cache",
        default=None,
        help="an .npz of the Dopri8 1e-10 release points: loaded if present, else written",
    )
    args = parser.parse_args()
    cells = None if args.cells is None else [[float(v) for v in c.split(",")] for c in args.cells]
    mission = paper.paper_mission()
    cants, phi, theta = bench_grid.problem(n_draws=args.draws, cells=cells)
    n = cants.shape[0] * phi.shape[0]
    results = {"machine": bench_grid.machine(), "trajectories": n, "rows": []}
    print(json.dumps(results["machine"]), flush=True)

    def fly(opts):
        return bench_grid.run(mission, cants, phi, theta, opts)

    reference = {}
    # what the reference is of: a cache made with other tables or another grid is not used
    key = fingerprint(mission, cants, phi, theta)
    if args.reference_cache and os.path.exists(args.reference_cache):
        with np.load(args.reference_cache) as saved:
            if str(saved.get("fingerprint", "")) != key:
                parser.error(
                    f"--reference-cache {args.reference_cache}: made for another mission or grid "
                    "(its fingerprint differs); remove it or name another file"
                )
            reference = {f: SavedReference(saved[f"{f}_release"]) for f in ("body", "non_rolling")}
        args.no_reference = True
    if not args.no_reference:
        for frame in ("body", "non_rolling"):
            start = time.perf_counter()
            out = jax.block_until_ready(fly(options(frame, "dopri8", 1e-10)))
            reference[frame] = out
            print(
                json.dumps(
                    {
                        "reference": frame,
                        "s": time.perf_counter() - start,
                        "steps_median": float(np.median(out.block_steps[:, 0])),
                        "steps_max": int(np.max(out.block_steps[:, 0])),
                        "all_succeeded": bool(out.success.all()),
                    }
                ),
                flush=True,
            )
        gap = float(
            jnp.max(
                jnp.linalg.norm(
                    reference["non_rolling"].release_position - reference["body"].release_position,
                    axis=-1,
                )
            )
        )
        area_gap = float(
            np.max(
                np.abs(
                    bench_grid.areas(reference["non_rolling"])
                    / bench_grid.areas(reference["body"])
                    - 1
                )
            )
        )
        results["reference_gap"] = {"max_release_m": gap, "max_area_rel": area_gap}
        print(json.dumps(results["reference_gap"]), flush=True)
        if args.reference_cache:
            os.makedirs(os.path.dirname(args.reference_cache) or ".", exist_ok=True)
            np.savez(
                args.reference_cache,
                fingerprint=key,
                **{f"{f}_release": np.asarray(r.release_position) for f, r in reference.items()},
            )
    pids = [tuple(float(v) for v in pid.split(",")) for pid in args.pids]
    if any(len(pid) != 2 for pid in pids):
        parser.error(f"--pids {args.pids}: each entry is 'pcoeff,icoeff', e.g. 0.4,0.3")
    coasts = [None if c == "same" else c for c in args.coast_solvers]
    rows = [
        (f, r, pid, c) for f in args.frames for r in args.rtols for pid in pids for c in coasts
    ]
    if args.alternate:
        # every row compiled first, then their warm calls interleaved
        names = [
            f"{f} rtol {r:g} pid {p[0]:g},{p[1]:g}" + ("" if c is None else f" coast {c}")
            for f, r, p, c in rows
        ]
        opts = {n: options(f, "tsit5", *row) for n, (f, *row) in zip(names, rows, strict=True)}
        for n in names:
            jax.block_until_ready(fly(opts[n]))
        times = {n: [] for n in names}
        for _ in range(args.alternate):
            for n in names:
                start = time.perf_counter()
                jax.block_until_ready(fly(opts[n]))
                times[n].append(time.perf_counter() - start)
        row = {f"{n} warm_s": sorted(t) for n, t in times.items()}
        row.update({f"{n} median_s": float(np.median(t)) for n, t in times.items()})
        row.update({f"{n} min_s": float(np.min(t)) for n, t in times.items()})
        with open("/proc/loadavg") as f:
            row["loadavg_after"] = f.read().split()[:3]
        results["alternate"] = row
        print(json.dumps(row), flush=True)
    for frame, rtol, pid, coast in () if args.alternate else rows:
        opts = options(frame, "tsit5", rtol, pid, coast)
        out, first, warm = bench_grid.timed(lambda opts=opts: fly(opts), repeats=args.repeats)
        steps = np.asarray(out.block_steps[:, 0])
        row = {
            "frame": frame,
            "solver": "tsit5",
            "rtol": rtol,
            "pcoeff_icoeff": pid,
            "coast_solver": coast or "tsit5",
            "first_call_s": first,
            "warm_median_s": warm,
            "steps_per_trajectory": {
                "min": int(steps.min()),
                "median": float(np.median(steps)),
                "max": int(steps.max()),
            },
            "all_succeeded": bool(out.success.all()),
        }
        if reference:
            ref = reference["body"]
            row["max_release_error_m"] = float(
                jnp.max(jnp.linalg.norm(out.release_position - ref.release_position, axis=-1))
            )
            row["max_area_rel_error"] = float(
                np.max(np.abs(bench_grid.areas(out) / bench_grid.areas(ref) - 1))
            )
        results["rows"].append(row)
        print(json.dumps(row), flush=True)
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(results, f, indent=1)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
