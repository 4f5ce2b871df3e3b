"""Confidence-ellipse statistics and misalignment sampling."""

import math

import batch_helpers
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rocketjax.montecarlo import statistics as dispersion
from rocketjax.montecarlo.distributions import ThrustMisalignment


def test_ellipse_matches_an_independent_numpy_computation():
    rng = np.random.default_rng(3)
    points = rng.multivariate_normal([12_000.0, -300.0], [[4e6, 1.5e6], [1.5e6, 2e6]], size=100)
    e = dispersion.confidence_ellipse(jnp.asarray(points))
    cov = np.cov(points.T)  # unbiased, n - 1
    eigval, eigvec = np.linalg.eigh(cov)
    np.testing.assert_allclose(np.asarray(e.covariance), cov, rtol=1e-12)
    np.testing.assert_allclose(
        float(e.area), math.pi * 5.991464547 * np.sqrt(np.linalg.det(cov)), rtol=1e-9
    )
    np.testing.assert_allclose(
        np.asarray(e.semi_axes), np.sqrt(5.991464547 * eigval[::-1]), rtol=1e-9
    )
    major = eigvec[:, 1]
    angle = math.atan2(major[1], major[0])
    assert abs(math.sin(float(e.angle) - angle)) < 1e-9  # same axis (up to direction)


def test_ellipse_covers_95_percent_of_a_large_gaussian_sample():
    rng = np.random.default_rng(4)
    points = rng.multivariate_normal([0.0, 0.0], [[3.0, -1.0], [-1.0, 1.0]], size=200_000)
    e = dispersion.confidence_ellipse(jnp.asarray(points))
    inv = np.linalg.inv(np.asarray(e.covariance))
    d = points - np.asarray(e.centre)
    inside = np.einsum("ni,ij,nj->n", d, inv, d) <= dispersion.CHI2_2DOF_95
    # binomial standard error at n = 2e5 is 0.05 %: 0.3 % is 6 sigma
    assert abs(inside.mean() - 0.95) < 3e-3


def test_failed_points_are_excluded():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(50, 2))
    bad = points.copy()
    bad[3] = [1e9, 1e9]
    bad[7] = [np.nan, np.nan]
    weights = np.ones(50)
    weights[[3, 7]] = 0.0
    e_bad = dispersion.confidence_ellipse(jnp.asarray(bad), jnp.asarray(weights))
    e_ref = dispersion.confidence_ellipse(jnp.asarray(np.delete(points, [3, 7], axis=0)))
    assert float(e_bad.count) == 48
    np.testing.assert_allclose(float(e_bad.area), float(e_ref.area), rtol=1e-12)
    # a NaN point without a zero weight is dropped too (never kept silently)
    e_nan = dispersion.confidence_ellipse(jnp.asarray(np.where(np.isnan(bad), np.nan, points)))
    assert float(e_nan.count) == 49


def test_area_gradient_is_finite_and_scales():
    rng = np.random.default_rng(6)
    base = jnp.asarray(rng.normal(size=(100, 2)))

    def area(scale):
        return dispersion.confidence_ellipse(base * scale).area

    # area ∝ scale^2 exactly, so d area / d scale = 2 area / scale
    np.testing.assert_allclose(float(jax.grad(area)(3.0)), 2 * float(area(3.0)) / 3.0, rtol=1e-10)


def test_sampling_is_reproducible_and_has_the_paper_distribution():
    dist = batch_helpers.paper_misalignment()
    draws = dist.standard(jax.random.key(42), 20_000)
    again = dist.standard(jax.random.key(42), 20_000)
    np.testing.assert_array_equal(np.asarray(draws.normal), np.asarray(again.normal))
    phi, theta = dist.angles(draws)
    phi, theta = np.degrees(np.asarray(phi)), np.degrees(np.asarray(theta))
    # sample std of 2e4 normals: relative standard error 0.5 %; 2 % is 4 sigma
    np.testing.assert_allclose(phi.std(axis=0), 0.1, rtol=0.02)
    assert theta.min() >= 0.0 and theta.max() < 180.0
    np.testing.assert_allclose(theta.mean(axis=0), 90.0, atol=1.5)  # s.e. 0.37 deg
    assert abs(np.corrcoef(phi[:, 0], phi[:, 1])[0, 1]) < 0.03  # stages independent
    only_first = eqx.tree_at(
        lambda d: d.stage_mask, dist, jnp.array([1.0, 0.0]), is_leaf=lambda x: x is None
    ).angles(draws)[0]
    assert np.all(np.asarray(only_first)[:, 1] == 0.0)


def test_stratified_azimuths_are_evenly_spaced_per_group():
    dist = ThrustMisalignment(angle_std=[0.001, 0.001], stratified_azimuths=4)
    draws = dist.standard(jax.random.key(1), 12)
    _, theta = dist.angles(draws)
    theta = np.asarray(theta).reshape(3, 4, 2)
    spacing = np.diff(np.sort(theta, axis=1), axis=1)
    np.testing.assert_allclose(spacing, math.pi / 4, rtol=1e-12)
    normal = np.asarray(draws.normal).reshape(3, 4, 2)
    assert np.all(normal == normal[:, :1])  # one phi per group


def test_bad_sampling_input():
    with pytest.raises(ValueError, match="angle_std"):
        ThrustMisalignment(angle_std=[-0.1])
    with pytest.raises(ValueError, match="num_draws = 1"):
        batch_helpers.paper_misalignment(antithetic_upper_stages=True).standard(
            jax.random.key(0), 1
        )
