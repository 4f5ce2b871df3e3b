"""Dispersion studies: Monte Carlo x cant grid -> ellipses, release altitudes, spins per cell."""

import math

import jax
import jax.numpy as jnp
import numpy as np

from .batch import BatchOptions, TrajectoryOutputs, run_batch
from .dispersion import confidence_ellipse
from .mission import Mission
from .sampling import MisalignmentDistribution, draw, misalignment_angles, paper_distribution

MISALIGNED_STAGES = {"both": (1.0, 1.0), "1": (1.0, 0.0), "2": (0.0, 1.0)}


def cell_statistics(outputs: TrajectoryOutputs) -> list[dict]:
    """Per-cell summary (the ``dispersion`` JSON), leading axis of ``outputs`` = cells."""
    cells = []
    for c in range(outputs.success.shape[0]):
        success = np.asarray(outputs.success[c])
        ellipse = confidence_ellipse(
            outputs.release_position[c, :, :2], jnp.asarray(success, dtype=float)
        )
        spin = np.asarray(outputs.max_spin[c])[success]
        altitude = np.asarray(outputs.release_altitude[c])[success]
        cells.append(
            {
                "n": int(success.size),
                "failed": int((~success).sum()),
                "ellipse": {
                    "area_km2": float(ellipse.area) / 1e6,
                    "center_m": np.asarray(ellipse.centre).tolist(),
                    "semi_axes_m": np.asarray(ellipse.semi_axes).tolist(),
                    "angle_deg": math.degrees(float(ellipse.angle)),
                },
                "release_mean_altitude_m": float(altitude.mean()) if altitude.size else math.nan,
                "max_spin_rad_s": {
                    f"burn{k + 1}": float(spin[:, k].mean()) if spin.size else math.nan
                    for k in range(outputs.max_spin.shape[-1])
                },
            }
        )
    return cells


def run_dispersion(
    mission: Mission,
    cants_deg,
    num_draws=100,
    seed=0,
    misaligned="both",
    distribution: MisalignmentDistribution | None = None,
    options: BatchOptions | None = None,
):
    """Fly ``num_draws`` misalignment draws for every cant cell (rows of ``cants_deg``, one
    column per fin set, degrees) in one batched call. Returns (outputs, per-cell statistics)."""
    if misaligned not in MISALIGNED_STAGES:
        raise ValueError(f"misaligned = {misaligned!r}; allowed: {sorted(MISALIGNED_STAGES)}")
    distribution = (
        paper_distribution(mission.rocket.num_stages) if distribution is None else (distribution)
    )
    draws = draw(jax.random.key(seed), num_draws, distribution)
    phi, theta = misalignment_angles(draws, distribution, MISALIGNED_STAGES[misaligned])
    cants = jnp.radians(jnp.atleast_2d(jnp.asarray(cants_deg, dtype=float)))
    outputs = run_batch(mission, cants, phi, theta, options)
    return outputs, cell_statistics(outputs)
