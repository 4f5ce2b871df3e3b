"""Benchmark: the optimiser's objective (area and its gradient, 100 draws of the smooth
distribution, rtol 1e-6) as the shared module-level compiled function that
``optimize.make_objective`` now returns, against the per-call closure ``jax.jit`` it replaced
(mission, draws and options baked in as constants). Same process, same draws, median of 5 warm
calls each; the gradients must agree to 1e-9 of their size.

    python benchmarks/bench_objective.py
"""

import json
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from rocketjax import optimize
from rocketjax.montecarlo import gradients
from rocketjax.studies.paper import rocket as paper


def closure_objective(mission, draws, uncertainty, options):
    """The earlier form, for comparison: a fresh ``jax.jit`` closing over everything."""

    def area_km2(cant_deg):
        canted = eqx.tree_at(
            lambda m: m.rocket, mission, mission.rocket.with_cant(jnp.radians(cant_deg))
        )
        stats = gradients.dispersion_statistics(canted, uncertainty, draws, options)
        return stats["area"] / 1e6, stats

    value_and_grad = jax.jit(jax.value_and_grad(area_km2, has_aux=True))
    return lambda cant: value_and_grad(cant)


def measure(name, objective, cant):
    start = time.perf_counter()
    (area, _), grad = jax.block_until_ready(objective(cant))
    first = time.perf_counter() - start
    times = []
    for _ in range(5):
        start = time.perf_counter()
        jax.block_until_ready(objective(cant))
        times.append(time.perf_counter() - start)
    result = {
        "variant": name,
        "first_call_s": first,
        "warm_median_s": float(np.median(times)),
        "area_km2": float(area),
        "grad_km2_per_deg": np.asarray(grad).tolist(),
    }
    print(json.dumps(result), flush=True)
    return result


def main(num_draws=100):
    mission = paper.paper_mission()
    uncertainty = optimize.smooth_uncertainty()
    draws = uncertainty.sample(jax.random.key(0), num_draws, mission)
    options = optimize.default_options(num_draws)
    cant = jnp.array([0.5, 0.2])
    shared = measure(
        "shared (make_objective)",
        optimize.make_objective(mission, uncertainty, draws, options),
        cant,
    )
    closure = measure(
        "closure jax.jit", closure_objective(mission, draws, uncertainty, options), cant
    )
    # the compiled programs differ (constants folded vs inputs), so rounding differs: agree to
    # 1e-9 of the gradient's size (|grad| ~ 70 km²/deg), not per component (one is ~0.25)
    scale = np.max(np.abs(closure["grad_km2_per_deg"]))
    np.testing.assert_allclose(
        shared["grad_km2_per_deg"], closure["grad_km2_per_deg"], rtol=0, atol=1e-9 * scale
    )
    print(
        json.dumps(
            {"warm_ratio_shared_over_closure": shared["warm_median_s"] / closure["warm_median_s"]}
        )
    )


if __name__ == "__main__":
    main()
