"""Dispersion statistics of batched outputs (pure JAX, differentiable).

**Ellipses.** The confidence ellipse of 2-D points with sample covariance Σ (unbiased, n - 1) at
probability p: semi-axes sqrt(k² λ_i) along the eigenvectors of Σ, area π k² sqrt(det Σ), with
k² = χ²₂(p) = -2 ln(1 - p) (the 95 % ellipse: k² = 5.991). The nσ ellipse has k = n (it holds
1 - exp(-n²/2) of a normal population: 39.3 %, 86.5 %, 98.9 % for n = 1, 2, 3).

Failed trajectories are excluded through ``weights`` (1 = use, 0 = drop), never silently kept.
"""

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

CHI2_2DOF_95 = -2.0 * math.log(0.05)  # 5.991


class Ellipse(eqx.Module):
    """Confidence ellipse: ``centre`` (m), ``covariance`` (m²), ``semi_axes`` (major,
    minor, m), ``angle`` (rad, major axis from +x toward +y), ``area`` (m²), ``count``."""

    centre: Float[Array, "... 2"]
    covariance: Float[Array, "... 2 2"]
    semi_axes: Float[Array, "... 2"]
    angle: Float[Array, "..."]
    area: Float[Array, "..."]
    count: Float[Array, "..."]


def chi2_2dof(probability: float) -> float:
    """k² = χ²₂(p) = -2 ln(1 - p), the squared scale of the p-probability ellipse."""
    if not 0.0 < probability < 1.0:
        raise ValueError(f"probability = {probability}; allowed range (0, 1)")
    return -2.0 * math.log(1.0 - probability)


def sigma_probability(n_sigma: float) -> float:
    """Probability inside the nσ ellipse of a 2-D normal population: 1 - exp(-n²/2)."""
    return 1.0 - math.exp(-0.5 * n_sigma**2)


def confidence_ellipse(points, weights=None, probability=0.95) -> Ellipse:
    """Ellipse of ``points`` (n, 2) holding ``probability`` (default 95 %; for an nσ ellipse pass
    ``sigma_probability(n)``); ``weights`` (n,) of 0/1 masks failures."""
    k2 = CHI2_2DOF_95 if probability == 0.95 else chi2_2dof(probability)
    points = jnp.asarray(points)
    if weights is None:
        weights = jnp.ones(points.shape[0])
    weights = jnp.where(jnp.all(jnp.isfinite(points), axis=-1), weights, 0.0)
    safe = jnp.where(weights[:, None] > 0, points, 0.0)
    count = jnp.sum(weights)
    centre = jnp.sum(weights[:, None] * safe, axis=0) / count
    deviation = (safe - centre) * weights[:, None]
    covariance = deviation.T @ deviation / (count - 1.0)
    a, b, c = covariance[0, 0], covariance[0, 1], covariance[1, 1]
    det = a * c - b * b
    half_trace = 0.5 * (a + c)
    gap = jnp.sqrt(jnp.maximum(0.25 * (a - c) ** 2 + b * b, 1e-300))
    major, minor = half_trace + gap, jnp.maximum(half_trace - gap, 0.0)
    angle = 0.5 * jnp.arctan2(2 * b, a - c)
    semi_axes = jnp.sqrt(k2 * jnp.stack([major, minor]))
    area = math.pi * k2 * jnp.sqrt(det)
    return Ellipse(centre, covariance, semi_axes, angle, area, count)


def ellipse_outline(ellipse: Ellipse, n=200):
    """Points (n, 2) on the ellipse boundary (for plots)."""
    t = jnp.linspace(0.0, 2 * math.pi, n)
    major, minor = ellipse.semi_axes[0], ellipse.semi_axes[1]
    c, s = jnp.cos(ellipse.angle), jnp.sin(ellipse.angle)
    x = major * jnp.cos(t)
    y = minor * jnp.sin(t)
    return jnp.stack([ellipse.centre[0] + c * x - s * y, ellipse.centre[1] + s * x + c * y], -1)


def weighted_mean(values, weights):
    """Mean over the leading axis of ``values`` (n, ...) with 0/1 ``weights`` (n,)."""
    w = weights.reshape(weights.shape + (1,) * (values.ndim - 1))
    safe = jnp.where(w > 0, values, 0.0)
    return jnp.sum(w * safe, axis=0) / jnp.sum(weights)


def weighted_std(values, weights):
    """Sample standard deviation (n - 1) over the leading axis with 0/1 ``weights``."""
    w = weights.reshape(weights.shape + (1,) * (values.ndim - 1))
    mean = weighted_mean(values, weights)
    deviation = jnp.where(w > 0, values - mean, 0.0)
    return jnp.sqrt(jnp.sum(w * deviation**2, axis=0) / (jnp.sum(weights) - 1.0))


def quantiles(values, weights, q=(0.05, 0.5, 0.95)):
    """Quantiles (linear interpolation) over the leading axis of the members with weight 1;
    shape (len(q),) + values.shape[1:]."""
    w = weights.reshape(weights.shape + (1,) * (values.ndim - 1))
    masked = jnp.where(w > 0, values, jnp.nan)
    return jnp.nanquantile(masked, jnp.asarray(q), axis=0)
