"""Gradient-based fin-cant tuning: minimise the 95 % ellipse area over (δ1, δ2) subject to
spin limits, with optax.

The objective is the ellipse area of a fixed set of draws (common random numbers) drawn from
``smooth_distribution``: stratified azimuths (K evenly spaced θ per φ draw) plus antithetic
upper-stage angles. With plain random draws the area ripples with the stage-2 cant (period
~0.001°, amplitude ~0.08 %, so its slope swamps the trend); the smooth objective cuts that
ripple to ~0.0003 % (``benchmarks/RESULTS.md``). Adam steps are projected onto the spin limits
through a linear spin model (the spin is linear in the cants to ~0.1 %); the best iterate whose
actual mean max spins meet the limits is returned.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import optax

from .batch import BatchOptions
from .flight import SolverOptions
from .gradients import area_and_gradient_per_degree
from .mission import Mission
from .sampling import MisalignmentDistribution, draw


def smooth_distribution(num_stages=2, std_deg=0.1, azimuths=4) -> MisalignmentDistribution:
    return MisalignmentDistribution(
        angle_std=[math.radians(std_deg)] * num_stages,
        stratified_azimuths=azimuths,
        antithetic_upper_stages=True,
    )


def default_options(num_draws) -> BatchOptions:
    return BatchOptions(
        solver=SolverOptions(rtol=1e-6, atol=1e-6, max_steps=50_000),
        block_size=min(num_draws, 100),
        progress=False,
    )


def make_objective(mission: Mission, draws, distribution, options):
    """A compiled ``cant_deg -> ((area_km2, stats), d area / d cant_deg)`` (shares its compile
    with :func:`.gradients.area_and_gradient_per_degree` on the same shapes and options)."""

    def objective(cant_deg):
        area, grad, stats = area_and_gradient_per_degree(
            mission, cant_deg, draws, distribution, options
        )
        return (area, stats), grad

    return objective


#: Step of the spin model's forward differences, degrees (a start must leave this much room
#: below the 10° cant limit).
SPIN_MODEL_STEP_DEG = 0.05


def spin_model(mission: Mission, cant_deg, options, step_deg=SPIN_MODEL_STEP_DEG):
    """Linear model of the max spin in each burn: ω(δ) = ω0 + J (δ - δ0), from one batched
    forward call of three cells with no misalignment (spin barely depends on it)."""
    from .batch import run_batch

    base = jnp.asarray(cant_deg, dtype=float)
    cells = jnp.stack([base, base.at[0].add(step_deg), base.at[1].add(step_deg)])
    zeros = jnp.zeros((1, mission.rocket.num_stages))
    spins = np.asarray(
        run_batch(mission, jnp.radians(cells), zeros, zeros, options).max_spin[:, 0]
    )
    jacobian = np.stack([(spins[1] - spins[0]) / step_deg, (spins[2] - spins[0]) / step_deg], 1)
    return spins[0], jacobian


def project(cant, base, spin0, jacobian, limits, iterations=50):
    """Move ``cant`` (deg) into {δ >= 0, ω0 + J (δ - δ0) <= limits} by alternating projections."""
    cant = np.maximum(np.asarray(cant, dtype=float), 0.0)
    for _ in range(iterations):
        moved = False
        for row, limit, s0 in zip(jacobian, limits, spin0, strict=True):
            excess = s0 + row @ (cant - base) - limit
            if excess > 0:
                cant = np.maximum(cant - excess / (row @ row) * row, 0.0)
                moved = True
        if not moved:
            break
    return cant


def optimize_cant(
    mission: Mission,
    start_deg=(0.3, 0.05),
    max_spin=(26.0, 26.0),
    num_draws=100,
    seed=0,
    iterations=30,
    learning_rate=0.01,
    options=None,
    log=print,
):
    """Minimise the ellipse area over (δ1, δ2) in degrees with Adam, projecting each step onto
    the spin limits (linearised spin model, refreshed at the start; the true mean max spin of
    every iterate is checked). Returns a dict with the best feasible point (``cant1_deg``,
    ``cant2_deg``, ``area_km2``, ``max_spin_rad_s``), ``iterations`` and the ``path``."""
    distribution = smooth_distribution(mission.rocket.num_stages)
    draws = draw(jax.random.key(seed), num_draws, distribution)
    options = default_options(num_draws) if options is None else options
    objective = make_objective(mission, draws, distribution, options)
    limits = np.asarray(max_spin, dtype=float)
    # 0.5 % margin: the linear spin model is good to ~0.1 % over the feasible region
    spin0, jacobian = spin_model(mission, start_deg, options)
    base = np.asarray(start_deg, dtype=float)
    target = limits * 0.995
    optimiser = optax.adam(learning_rate)
    cant = jnp.asarray(project(start_deg, base, spin0, jacobian, target))
    state = optimiser.init(cant)
    path, best = [], None
    for iteration in range(iterations):
        (area, stats), grad = objective(cant)
        area = float(area)
        spin = np.asarray(stats["mean_max_spin"])
        feasible = bool(np.all(spin <= limits))
        point = {
            "iteration": iteration,
            "cant1_deg": float(cant[0]),
            "cant2_deg": float(cant[1]),
            "area_km2": area,
            "max_spin_rad_s": {"burn1": float(spin[0]), "burn2": float(spin[1])},
            "feasible": feasible,
            "grad_km2_per_deg": [float(g) for g in np.asarray(grad)],
        }
        path.append(point)
        if feasible and (best is None or area < best["area_km2"]):
            best = point
        log(
            f"iter {iteration:3d}: δ1 {float(cant[0]):.4f}° δ2 {float(cant[1]):.4f}° "
            f"area {area:8.3f} km² ω1 {spin[0]:6.2f} ω2 {spin[1]:6.2f} rad/s"
            f"{'' if feasible else '  (spin limit exceeded)'}"
        )
        updates, state = optimiser.update(grad, state)
        cant = jnp.asarray(
            project(optax.apply_updates(cant, updates), base, spin0, jacobian, target)
        )
    if best is None:
        raise RuntimeError("no iterate met the spin limits; start inside them or relax them")
    return {
        "cant1_deg": best["cant1_deg"],
        "cant2_deg": best["cant2_deg"],
        "area_km2": best["area_km2"],
        "max_spin_rad_s": best["max_spin_rad_s"],
        "iterations": iterations,
        "best_iteration": best["iteration"],
        "path": path,
        "draws": num_draws,
        "seed": seed,
        "objective": "ellipse area, stratified azimuths (K=4) + antithetic upper stages",
    }
