"""Differentiable dispersion statistics: the 95 % ellipse area (and other batch scalars) as a
pure function of the cant angles and any other continuous parameter, for ``jax.grad``.

The draws are held fixed (common random numbers: standardised ``MisalignmentDraws`` scaled by the
distribution), the blocks of ``batch.solve_block`` run one after another under ``lax.map`` on one
device (reverse mode through ``shard_map`` is not supported by diffrax/equinox here), and each
solve uses diffrax's ``RecursiveCheckpointAdjoint``, whose memory is a fixed number of
checkpoints per phase (equinox's default ~sqrt(2 max_steps): 316 for 50,000 steps), not the
number of steps taken.

The derivative is that of the discretised statistic actually computed — ripple included: with a
finite set of draws the area oscillates with cant by ~1 % (the roll angle accumulated by burnout
rotates each draw's deflection), and ``jax.grad`` returns the slope of that ripple. Use
``smooth_objective`` (stratified azimuths, more draws) for optimisation.
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from .batch import BatchOptions, solve_block
from .dispersion import confidence_ellipse
from .mission import Mission
from .sampling import MisalignmentDistribution, MisalignmentDraws, misalignment_angles


def cell_outputs(mission: Mission, cant, phi, theta, options: BatchOptions):
    """Release points (N, 3), max spin (N, n_stages) and success (N,) of one cant cell, as a
    differentiable function (N must be a multiple of ``options.block_size`` or smaller)."""
    n = phi.shape[0]
    block = min(options.block_size, n)
    if n % block:
        raise ValueError(f"{n} draws is not a multiple of block_size {block}")
    phi_blocks = phi.reshape(n // block, block, -1)
    theta_blocks = theta.reshape(n // block, block, -1)
    release, spin, success, _ = jax.lax.map(
        lambda args: solve_block(mission, cant, args[0], args[1], options),
        (phi_blocks, theta_blocks),
    )
    return (release.reshape(n, 3), spin.reshape(n, -1), success.reshape(n))


def dispersion_statistics(
    mission: Mission,
    cant,
    draws: MisalignmentDraws,
    distribution: MisalignmentDistribution,
    options: BatchOptions,
    stage_mask=None,
):
    """Dict of scalars: ``area`` (m²), ``mean_altitude`` (m), ``mean_max_spin`` (rad/s, per
    stage), ``failed`` (count). Differentiable in ``mission``, ``cant`` and ``distribution``."""
    phi, theta = misalignment_angles(draws, distribution, stage_mask)
    release, spin, success = cell_outputs(mission, cant, phi, theta, options)
    weights = success.astype(release.dtype)
    ellipse = confidence_ellipse(release[:, :2], weights)
    count = jnp.sum(weights)
    safe_spin = jnp.where(success[:, None], spin, 0.0)
    safe_altitude = jnp.where(success, -release[:, 2], 0.0)
    return {
        "area": ellipse.area,
        "mean_altitude": jnp.sum(safe_altitude) / count,
        "mean_max_spin": jnp.sum(safe_spin, axis=0) / count,
        "failed": jnp.sum(1 - weights),
    }


def _area_km2(cant_deg, mission, draws, distribution, options):
    stats = dispersion_statistics(mission, jnp.radians(cant_deg), draws, distribution, options)
    return stats["area"] / 1e6, stats


# One module-level compiled function, with everything passed as arguments (nothing closed over):
# callers with the same shapes and options share one compile (the reverse pass takes ~50 s to
# compile on 2 cores), e.g. a notebook's gradient check and `optimize_cant` after it.
_area_value_and_grad = eqx.filter_jit(jax.value_and_grad(_area_km2, has_aux=True))


def area_and_gradient_per_degree(mission, cant_deg, draws, distribution, options):
    """Ellipse area (km²), its gradient with respect to (δ1, δ2) in km² per degree, and the
    statistics dict of :func:`dispersion_statistics`."""
    (area, stats), grad = _area_value_and_grad(
        jnp.asarray(cant_deg, dtype=float), mission, draws, distribution, options
    )
    return area, grad, stats
