"""Monte Carlo sampling of thrust misalignment (the paper's Sect. 3.2.1).

Per stage, independently: the misalignment angle phi ~ N(0, sigma) (signed) and its azimuth
theta ~ U(theta_low, theta_high) (the paper: sigma = 0.1 deg, theta in [0, 180 deg)). Draws are
reparameterised — phi = sigma z with z ~ N(0, 1) fixed by the key — so derivatives with respect to
sigma are taken with the draws held fixed (common random numbers).

``stratified_azimuths = K > 0`` replaces the random azimuths by K evenly spaced values for each
phi draw (theta_j = theta_low + (j + u)(theta_high - theta_low)/K with one random offset u per
group), which cancels the low harmonics of the roll phase in the dispersion statistics.

``antithetic_upper_stages = True`` pairs every draw with a copy whose upper-stage angles are
negated (stage 1 unchanged): the stage-1/upper-stage cross terms of the sample covariance then
cancel exactly, and with them the fast ripple of the area in the upper-stage cant (the upper
stage's roll angle at its ignition changes by ~2 pi per 0.001 deg of its cant).
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._validate import check_nonnegative, check_range


class MisalignmentDistribution(eqx.Module):
    """Distribution of (phi, theta) per stage; ``angle_std`` (rad) has one entry per stage."""

    angle_std: Float[Array, " s"] = eqx.field(
        converter=lambda v: jnp.atleast_1d(jnp.asarray(v, dtype=float))
    )
    azimuth_low: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)
    azimuth_high: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=math.pi)
    stratified_azimuths: int = eqx.field(static=True, default=0)
    antithetic_upper_stages: bool = eqx.field(static=True, default=False)

    def __check_init__(self):
        check_nonnegative("MisalignmentDistribution", "angle_std", self.angle_std, "rad")
        check_range(
            "MisalignmentDistribution",
            "angle_std",
            self.angle_std,
            0.0,
            math.radians(5.0),
            unit="rad",
        )
        if self.stratified_azimuths < 0:
            raise ValueError(
                f"MisalignmentDistribution.stratified_azimuths = "
                f"{self.stratified_azimuths}; must be >= 0"
            )

    @property
    def num_stages(self) -> int:
        return self.angle_std.shape[0]


def paper_distribution(num_stages=2, std_deg=0.1) -> MisalignmentDistribution:
    return MisalignmentDistribution(angle_std=[math.radians(std_deg)] * num_stages)


class MisalignmentDraws(eqx.Module):
    """Standardised draws: ``normal`` (n, s) ~ N(0, 1) and ``uniform`` (n, s) in [0, 1)."""

    normal: Float[Array, "n s"]
    uniform: Float[Array, "n s"]

    @property
    def num_draws(self) -> int:
        return self.normal.shape[0]


def _without_antithetic(distribution):
    return MisalignmentDistribution(
        angle_std=distribution.angle_std,
        azimuth_low=distribution.azimuth_low,
        azimuth_high=distribution.azimuth_high,
        stratified_azimuths=distribution.stratified_azimuths,
    )


def draw(key, num_draws: int, distribution: MisalignmentDistribution) -> MisalignmentDraws:
    """Standardised draws for ``num_draws`` flights (seeded by the ``jax.random`` key)."""
    if num_draws < 2:
        raise ValueError(f"num_draws = {num_draws}; need at least 2 for a covariance")
    if distribution.antithetic_upper_stages:
        if num_draws % 2:
            raise ValueError(f"num_draws = {num_draws}; antithetic pairs need an even number")
        half = draw(key, num_draws // 2, _without_antithetic(distribution))
        sign = jnp.ones(distribution.num_stages).at[1:].set(-1.0)
        return MisalignmentDraws(
            normal=jnp.concatenate([half.normal, half.normal * sign]),
            uniform=jnp.concatenate([half.uniform, half.uniform]),
        )
    s = distribution.num_stages
    k_normal, k_uniform = jax.random.split(key)
    k = distribution.stratified_azimuths
    if k == 0:
        normal = jax.random.normal(k_normal, (num_draws, s))
        uniform = jax.random.uniform(k_uniform, (num_draws, s))
    else:
        groups = -(-num_draws // k)
        normal = jnp.repeat(jax.random.normal(k_normal, (groups, s)), k, axis=0)[:num_draws]
        offset = jax.random.uniform(k_uniform, (groups, 1, s))
        uniform = ((jnp.arange(k)[None, :, None] + offset) / k).reshape(groups * k, s)
        uniform = uniform[:num_draws]
    return MisalignmentDraws(normal=normal, uniform=uniform)


def misalignment_angles(
    draws: MisalignmentDraws, distribution: MisalignmentDistribution, stage_mask=None
):
    """(phi, theta), each (n, s) in rad. ``stage_mask`` (s,) of 0/1 switches stages off."""
    phi = draws.normal * distribution.angle_std
    if stage_mask is not None:
        phi = phi * jnp.asarray(stage_mask, dtype=float)
    theta = distribution.azimuth_low + draws.uniform * (
        distribution.azimuth_high - distribution.azimuth_low
    )
    return phi, theta
