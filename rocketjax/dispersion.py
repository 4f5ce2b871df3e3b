"""Dispersion statistics of release points (pure JAX, differentiable).

The 95 % confidence ellipse of 2-D points with sample covariance Σ (unbiased, n - 1): semi-axes
sqrt(χ²₂(0.95) λ_i) along the eigenvectors of Σ, area π χ²₂(0.95) sqrt(det Σ), with
χ²₂(0.95) = -2 ln(0.05) = 5.991. Failed trajectories are excluded through ``weights`` (1 = use,
0 = drop), never silently kept.
"""

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

CHI2_2DOF_95 = -2.0 * math.log(0.05)  # 5.991


class Ellipse(eqx.Module):
    """95 % confidence ellipse: ``centre`` (m), ``covariance`` (m²), ``semi_axes`` (major,
    minor, m), ``angle`` (rad, major axis from +x toward +y), ``area`` (m²), ``count``."""

    centre: Float[Array, "... 2"]
    covariance: Float[Array, "... 2 2"]
    semi_axes: Float[Array, "... 2"]
    angle: Float[Array, "..."]
    area: Float[Array, "..."]
    count: Float[Array, "..."]


def confidence_ellipse(points, weights=None) -> Ellipse:
    """Ellipse of ``points`` (n, 2); ``weights`` (n,) of 0/1 masks failures."""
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
    semi_axes = jnp.sqrt(CHI2_2DOF_95 * jnp.stack([major, minor]))
    area = math.pi * CHI2_2DOF_95 * jnp.sqrt(det)
    return Ellipse(centre, covariance, semi_axes, angle, area, count)


def ellipse_outline(ellipse: Ellipse, n=200):
    """Points (n, 2) on the ellipse boundary (for plots)."""
    t = jnp.linspace(0.0, 2 * math.pi, n)
    major, minor = ellipse.semi_axes[0], ellipse.semi_axes[1]
    c, s = jnp.cos(ellipse.angle), jnp.sin(ellipse.angle)
    x = major * jnp.cos(t)
    y = minor * jnp.sin(t)
    return jnp.stack([ellipse.centre[0] + c * x - s * y, ellipse.centre[1] + s * x + c * y], -1)
