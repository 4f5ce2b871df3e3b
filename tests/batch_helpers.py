"""Shorthands of the tests for the paper's misalignment draws and cant cells."""

import math

import jax

from rocketjax.montecarlo import batch
from rocketjax.montecarlo.distributions import ThrustMisalignment


def paper_misalignment(num_stages=2, std_deg=0.1, **kwargs) -> ThrustMisalignment:
    """φ ~ N(0, ``std_deg``²), θ ~ U(0°, 180°) per stage."""
    return ThrustMisalignment(angle_std=[math.radians(std_deg)] * num_stages, **kwargs)


def misalignment_angles(seed: int, num_draws: int, distribution=None):
    """(φ, θ), each (num_draws, num_stages), rad, from ``jax.random.key(seed)``."""
    distribution = paper_misalignment() if distribution is None else distribution
    return distribution.angles(distribution.standard(jax.random.key(seed), num_draws))


def run_cants(mission, cants, phi, theta, options=None):
    """``run_batch`` over cant cells (C, n_fin_sets) x misalignment draws (N, n_stages)."""
    return batch.run_batch(
        mission,
        batch.misalignment_draws(mission, phi, theta),
        batch.cant_grid(mission, cants),
        options,
    )
