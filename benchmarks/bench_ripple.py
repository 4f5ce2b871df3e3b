"""The ripple of the 95 % ellipse area in the cant angles, before and after smoothing.

For each sampling scheme and draw count, the area is computed on a fine scan of one cant
(21 cells around a centre, all in one batched call); the ripple is the largest deviation from a
quadratic fit, as a fraction of the mean area, and the period is estimated from the zero
crossings of the residual.

    python benchmarks/bench_ripple.py
"""

import json
import math
import os

import jax

jax.config.update("jax_num_cpu_devices", os.cpu_count() or 1)

import numpy as np  # noqa: E402

import rocketjax as rj  # noqa: E402
from rocketjax import optimize  # noqa: E402
from rocketjax.montecarlo import batch  # noqa: E402
from rocketjax.montecarlo import statistics as dispersion  # noqa: E402
from rocketjax.montecarlo.uncertainty import default_misalignment  # noqa: E402
from rocketjax.studies.paper import rocket as paper  # noqa: E402

OPTIONS = batch.BatchOptions(
    solver=rj.SolverOptions(rtol=1e-7, atol=1e-7, max_steps=100_000), progress=False
)


def scan(mission, distribution, draws, axis, centre, step, count=21, seed=0):
    phi, theta = distribution.angles(distribution.standard(jax.random.key(seed), draws))
    offsets = (np.arange(count) - count // 2) * step
    cells = np.tile(np.asarray(centre, dtype=float), (count, 1))
    cells[:, axis] += offsets
    out = batch.run_batch(
        mission,
        batch.misalignment_draws(mission, phi, theta),
        batch.cant_grid(mission, np.radians(cells)),
        OPTIONS,
    )
    area = (
        np.array(
            [
                float(dispersion.confidence_ellipse(out.release_position[c, :, :2]).area)
                for c in range(count)
            ]
        )
        / 1e6
    )
    residual = area - np.polyval(np.polyfit(offsets, area, 2), offsets)
    crossings = np.count_nonzero(np.diff(np.sign(residual)) != 0)
    span = offsets[-1] - offsets[0]
    period = 2 * span / crossings if crossings else math.inf
    return {
        "ripple_fraction": float(np.max(np.abs(residual)) / area.mean()),
        "period_deg": period,
        "mean_area_km2": float(area.mean()),
    }


def main():
    mission = paper.paper_mission()
    schemes = {
        "random": lambda: default_misalignment(2).sources[0].distribution,
        "stratified K=4 + antithetic": lambda: (
            optimize.smooth_uncertainty().sources[0].distribution
        ),
    }
    for centre in ([0.5, 0.1], [0.2, 0.05]):
        for name, make in schemes.items():
            for draws in (40, 100, 400):
                for axis, step in ((0, 0.002), (1, 0.0002)):
                    row = {
                        "scheme": name,
                        "draws": draws,
                        "centre_deg": centre,
                        "cant": f"delta{axis + 1}",
                        "step_deg": step,
                    }
                    row.update(scan(mission, make(), draws, axis, centre, step))
                    print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
