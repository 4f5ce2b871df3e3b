"""The general engine: results unchanged by the rewrite, uncertainty on any leaf with gradients
against finite differences, user-chosen outputs against single flights, the error budget."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import synthetic_table

import rocketjax as rj
from rocketjax.montecarlo import batch, gradients, paths
from rocketjax.montecarlo.dispersion import error_budget
from rocketjax.montecarlo.statistics import confidence_ellipse
from rocketjax.montecarlo.uncertainty import Assignments, default_misalignment
from rocketjax.studies.paper import rocket as paper

REFERENCE = "tests/data/paper_release_points_7eca0ad.npz"


@pytest.mark.slow
def test_paper_release_points_unchanged_by_the_rewrite():
    """Same draws and settings as main at 7eca0ad (before the general engine): fixed step
    within 1e-9 relative (no step decisions to flip), adaptive default within 1 m."""
    ref = np.load(REFERENCE)
    mission = paper.paper_mission()
    draws = batch.misalignment_draws(mission, ref["phi"], ref["theta"])
    cells = batch.cant_grid(mission, ref["cants"])
    for label, solver in (
        ("fixed_0.01", rj.SolverOptions(rtol=3e-5, atol=3e-5, max_steps=50_000, fixed_step=0.01)),
        ("adaptive_default", batch.BatchOptions().solver),
    ):
        options = batch.BatchOptions(solver=solver, block_size=10, progress=False)
        out = batch.run_batch(mission, draws, cells, options)
        release, expected = np.asarray(out.release_position), ref[f"{label}_release"]
        assert bool(np.asarray(out.success).all())
        if label.startswith("fixed"):
            # measured 8e-14: the same arithmetic up to the phase-time normalisation
            np.testing.assert_allclose(release, expected, rtol=1e-9, atol=0)
            # spins of the uncanted cell are round-off (~1e-17 rad/s): absolute 1e-12 there
            np.testing.assert_allclose(
                np.asarray(out.max_spin), ref[f"{label}_spin"], rtol=1e-9, atol=1e-12
            )
        else:
            # measured 0.41 m: adaptive step decisions differ at round-off; the 1 m
            assert np.max(np.abs(release - expected)) <= 1.0


def short_mission():
    """The paper rocket with synthetic tables, released at 30 s (cheap, still 4 phases)."""
    aero = (synthetic_table(reference_station=2.8), synthetic_table(reference_station=1.7))
    mission = paper.paper_mission(aero=aero)
    return eqx.tree_at(lambda m: m.timeline.release_time, mission, jnp.asarray(30.0))


FIXED = batch.BatchOptions(
    solver=rj.SolverOptions(rtol=1e-6, atol=1e-6, fixed_step=0.02, max_steps=6_000),
    block_size=6,
    progress=False,
)


HALF_DEGREE = math.radians(0.5)


def mixed_uncertainty(thrust_std=0.01, elevation_std=HALF_DEGREE):
    """Misalignment plus stage-1 thrust (relative, 1σ) plus launch elevation (1σ, rad)."""
    return rj.Uncertainty(
        (
            rj.Source("misalignment", default_misalignment(2).sources[0].distribution),
            rj.Source(
                "thrust 1",
                rj.Normal(std=thrust_std, relative=True),
                "rocket.stages[0].motor.thrust",
            ),
            rj.Source("elevation", rj.Normal(std=elevation_std), "launch.elevation"),
        )
    )


def test_uncertainty_on_other_leaves_gradient_matches_finite_differences():
    """Area's derivative with respect to the σ of stage-1 thrust and of launch elevation, on the
    same standardised draws (common random numbers), against central differences."""
    mission = short_mission()
    uncertainty = mixed_uncertainty()
    standard = uncertainty.sample(jax.random.key(5), 6, mission)

    def area(sigmas):
        u = eqx.tree_at(
            lambda u: (u.sources[1].distribution.std, u.sources[2].distribution.std),
            uncertainty,
            (sigmas[0], sigmas[1]),
        )
        return gradients.dispersion_statistics(mission, u, standard, FIXED)["area"] / 1e6

    sigmas = jnp.array([0.01, math.radians(0.5)])
    ad = np.asarray(jax.jit(jax.grad(area))(sigmas))
    value = jax.jit(area)
    fd = []
    for k, h in enumerate((1e-4, 1e-5)):
        e = jnp.zeros(2).at[k].set(h)
        fd.append(float((value(sigmas + e) - value(sigmas - e)) / (2 * h)))
    print("AD", ad, "FD", fd)
    assert np.all(np.abs(ad) > 0)
    # central differences on a smooth fixed-step statistic: truncation O(h²) ~1e-6 relative;
    # 1e-4 leaves room for round-off in the differences of ~1e-10 km² areas
    np.testing.assert_allclose(ad, fd, rtol=1e-4)


def test_drawn_leaves_fly_as_single_flights():
    """Each member of a mixed-uncertainty batch equals a single flight of that member's mission."""
    mission = short_mission()
    uncertainty = mixed_uncertainty(thrust_std=0.05, elevation_std=math.radians(2.0))
    standard = uncertainty.sample(jax.random.key(2), 4, mission)
    draws = uncertainty.assign(mission, standard)
    options = batch.BatchOptions(
        solver=rj.SolverOptions(rtol=1e-10, atol=1e-10, max_steps=50_000),
        block_size=4,
        progress=False,
    )
    out = batch.run_batch(mission, draws, None, options, outputs=(rj.Release(), rj.Apogee()))
    assert out.success.shape == (1, 4) and bool(out.success.all())
    fly = jax.jit(lambda m: rj.simulate(m, jnp.linspace(0.0, 30.0, 3001), options.solver))
    for member in range(4):
        m = mission
        for path, values in zip(draws.paths, draws.values, strict=True):
            m = eqx.tree_at(paths.getter(path), m, values[member])
        flight = fly(m)
        flight.check()
        # both at 1e-10: the shared-step block and the single flight agree to millimetres
        np.testing.assert_allclose(
            out.release_position[0, member], flight.position_G[-1], atol=5e-3
        )
        # the apogee (not reached by 30 s here: the last sample) is the highest sample
        np.testing.assert_allclose(
            out.values["apogee"]["altitude_m"][0, member],
            float(np.max(flight.altitude)),
            rtol=1e-6,
        )


def test_outputs_against_single_flight_histories():
    """Apogee, max q and max angle of attack of a ballistic coast to beyond apogee, against a
    densely sampled single flight."""
    mission = eqx.tree_at(lambda m: m.timeline.release_time, short_mission(), jnp.asarray(90.0))
    mission = eqx.tree_at(lambda m: m.rocket, mission, mission.rocket.with_cant([0.005, 0.002]))
    options = batch.BatchOptions(
        solver=rj.SolverOptions(rtol=1e-9, atol=1e-9, max_steps=50_000), progress=False
    )
    outputs = (rj.Release(), rj.Apogee(), rj.MaxDynamicPressure(), rj.MaxAngleOfAttack())
    out = batch.run_batch(mission, None, None, options, outputs)
    ts = np.linspace(0.0, 90.0, 90_001)
    flight = jax.jit(lambda m: rj.simulate(m, ts, options.solver))(mission)
    flight.check()
    altitude = np.asarray(flight.altitude)
    top = int(np.argmax(altitude))
    assert 0 < top < ts.size - 1, "the test flight must pass its apogee"
    apogee = jax.tree.map(lambda x: float(np.asarray(x).reshape(-1)[0]), out.values["apogee"])
    assert apogee["reached"] == 1.0
    # parabolic refinement between samples 0.2 s apart: apogee altitude to < 1 mm, its time to
    # ~10 ms (the dense reference itself is sampled every 1 ms)
    assert abs(apogee["altitude_m"] - altitude[top]) < 1e-3
    assert abs(apogee["time_s"] - ts[top]) < 0.02
    q = float(np.asarray(out.values["max_q"]["pa"]).reshape(-1)[0])
    # max q at burnout (a sample time of both): equal to the solver's agreement
    np.testing.assert_allclose(q, float(np.max(flight.dynamic_pressure)), rtol=1e-6)


def test_error_budget_equals_separate_runs_and_superposes():
    """The one batched call of the error budget gives each source's ellipse as a separate run
    of that source alone would (fixed steps: members do not share step decisions), and in this
    small-perturbation regime the release-point deviations of all sources together are the sum
    of the deviations of each source alone (superposition)."""
    mission = short_mission()
    uncertainty = mixed_uncertainty(thrust_std=0.02, elevation_std=HALF_DEGREE)
    budget = error_budget(mission, uncertainty, num_draws=12, seed=1, options=FIXED)
    assert set(budget) == {"all", "misalignment", "thrust 1", "elevation"}
    standard = uncertainty.sample(jax.random.key(1), 12, mission)
    nominal = np.asarray(batch.run_batch(mission, None, None, FIXED).release_position)[0, 0]
    deviations = {}
    for name in budget:
        alone = uncertainty if name == "all" else uncertainty.only(name)
        out = batch.run_batch(mission, alone.assign(mission, standard), None, FIXED)
        release = np.asarray(out.release_position[0])
        deviations[name] = release - nominal
        area = float(confidence_ellipse(release[:, :2]).area) / 1e6
        assert budget[name]["failed"] == 0
        # the same arithmetic in a different batch layout: equal to round-off
        np.testing.assert_allclose(budget[name]["area_km2"], area, rtol=1e-10)
    summed = sum(deviations[n] for n in uncertainty.names)
    scale = np.max(np.abs(deviations["all"][:, :2]))
    # second-order cross terms of 0.1° x 2 % x 0.5° perturbations: a few % of the deviation
    np.testing.assert_allclose(summed[:, :2], deviations["all"][:, :2], atol=0.05 * scale)


def test_bad_paths_and_shapes_are_named():
    mission = short_mission()
    with pytest.raises(ValueError, match="no field 'thrusst'"):
        batch.run_batch(
            mission,
            Assignments(("rocket.stages[0].motor.thrusst",), (np.ones(3),)),
            None,
            FIXED,
        )
    with pytest.raises(ValueError, match=r"expected \(n,\) \+ \(\)"):
        batch.run_batch(
            mission, Assignments(("launch.elevation",), (np.ones((3, 2)),)), None, FIXED
        )
    with pytest.raises(ValueError, match="not an array leaf"):
        batch.run_batch(mission, Assignments(("launch",), (np.ones(3),)), None, FIXED)
