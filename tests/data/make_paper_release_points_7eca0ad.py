"""Reference release points of the engine before the general-engine rewrite (main at 7eca0ad).

Writes ``paper_release_points_7eca0ad.npz``: the paper rocket with its shipped tables, 20
misalignment draws (seed 0, φ ~ N(0, 0.1°), θ ~ U(0°, 180°)) x 2 cant cells ((0°, 0°) and
(0.5°, 0.1°)), block size 10, solved (a) with fixed 0.01 s Tsit5 steps and (b) with the default
adaptive Tsit5 3e-5; stored: the draws (``phi``, ``theta``, rad), ``cants`` (rad), and per
solver the release points (m), max spins (rad/s) and success flags.

It uses the old API and runs against a checkout of that commit, e.g. the one that
``benchmarks/bench_vs_baseline.py --baseline 7eca0ad`` extracts:

    cd build/baseline-7eca0ad && python ../../tests/data/make_paper_release_points_7eca0ad.py
"""

from pathlib import Path  # noqa: I001  (the old package layout of 7eca0ad)

import jax
import numpy as np

import rocketjax  # noqa: F401  (float64)
from rocketjax import paper
from rocketjax.batch import BatchOptions, run_batch
from rocketjax.flight import SolverOptions
from rocketjax.sampling import draw, misalignment_angles, paper_distribution

mission = paper.paper_mission()
dist = paper_distribution(2)
d = draw(jax.random.key(0), 20, dist)
phi, theta = misalignment_angles(d, dist)
cants = np.radians([[0.0, 0.0], [0.5, 0.1]])
out = {}
solvers = (
    ("fixed_0.01", SolverOptions(rtol=3e-5, atol=3e-5, max_steps=50_000, fixed_step=0.01)),
    ("adaptive_default", BatchOptions().solver),
)
for label, solver in solvers:
    options = BatchOptions(solver=solver, block_size=10, progress=False)
    o = run_batch(mission, cants, phi, theta, options)
    out[label] = dict(
        release=np.asarray(o.release_position),
        spin=np.asarray(o.max_spin),
        success=np.asarray(o.success),
    )
    print(label, np.asarray(o.release_position)[:, :2, :], np.asarray(o.success).all())
np.savez(
    Path(__file__).with_name("paper_release_points_7eca0ad.npz"),
    phi=np.asarray(phi),
    theta=np.asarray(theta),
    cants=cants,
    **{f"{k}_{f}": v for k, d_ in out.items() for f, v in d_.items()},
)
