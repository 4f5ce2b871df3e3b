"""The non-rolling (fixed-plane) state formulation against the body-frame one.

Two independent checks: (1) the chain rule: along the non-rolling field, the body-frame state
reconstructed from the non-rolling one must move exactly as the body-frame field says (the two
formulations are one ODE in two coordinates), at states where the loads depend on the roll (a
misaligned thrust during a burn) and where they do not; (2) flown: release points of a subset of
the paper grid, the spinning cells, from both formulations at a tight tolerance.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rocketjax as rj
from rocketjax import dynamics, quaternion
from rocketjax.montecarlo import batch
from rocketjax.studies.paper import rocket as paper


@pytest.fixture(scope="module")
def misaligned_mission():
    mission = paper.paper_mission()
    for k, (angle, azimuth) in enumerate(((0.002, 0.7), (0.0015, -2.1))):
        motor = lambda m, k=k: m.rocket.stages[k].motor  # noqa: E731
        mission = eqx.tree_at(
            lambda m, motor=motor: (
                motor(m).thrust_misalignment,
                motor(m).thrust_misalignment_azimuth,
            ),
            mission,
            (jnp.asarray(angle), jnp.asarray(azimuth)),
        )
    return mission


def test_roll_conversion_composes_rotations():
    q_n = quaternion.normalize(jnp.array([0.3, 0.2, -0.5, 0.7]))
    angle = 1.3
    y = jnp.concatenate([jnp.zeros(6), q_n, jnp.array([4.0, 0.2, -0.3]), jnp.array([angle])])
    y_b = dynamics.body_state(y)
    # R_b = R_n R_x(φ_r), and ω_n = R_x(φ_r) ω_b; round-off size (1e-15 on unit quantities)
    expected = quaternion.to_matrix(q_n) @ dynamics.roll_matrix(angle)
    np.testing.assert_allclose(quaternion.to_matrix(y_b[6:10]), expected, atol=1e-14)
    np.testing.assert_allclose(dynamics.roll_matrix(angle) @ y_b[10:13], y[10:13], atol=1e-14)
    # the spin component is the same in both frames
    assert float(y_b[10]) == float(y[10])


@pytest.mark.parametrize("phase_index", [0, 1, 3, 4])
def test_non_rolling_field_is_the_body_field_in_other_coordinates(misaligned_mission, phase_index):
    """d/dt body_state(y_n) = J · f_n(y_n) must equal f_b(body_state(y_n)) (chain rule)."""
    mission = misaligned_mission
    phase = mission.phases()[phase_index]
    t = 0.5 * (phase.t0 + phase.t1)
    q_n = quaternion.from_euler(0.4, 1.1, 0.3)
    rotation = quaternion.to_matrix(q_n)
    y_n = jnp.concatenate(
        [
            jnp.array([3000.0, 200.0, -25_000.0]),  # nose tip in flight, 25 km up
            rotation @ jnp.array([900.0, 12.0, -7.0]),  # at a small angle of attack
            q_n,
            jnp.array([40.0, 0.3, -0.2]),  # spin 40 rad/s, coning rates
            jnp.array([17.0]),  # roll angle (rad), several turns
        ]
    )
    args = (mission, phase)
    f_n = dynamics.non_rolling_field(t, y_n, args)
    _, moved = jax.jvp(dynamics.body_state, (y_n,), (f_n,))
    direct = dynamics.vector_field(t, dynamics.body_state(y_n), args)
    # The same arithmetic in other coordinates: agreement to round-off of the largest entries
    # (accelerations ~1e2 m/s^2, angular accelerations up to ~1e2 rad/s^2): 1e-9 relative.
    scale = np.abs(np.asarray(direct))
    np.testing.assert_allclose(moved, direct, rtol=1e-9, atol=1e-9 * scale.max())
    # In the motor-off phases the loads do not depend on the roll angle: the non-rolling
    # derivative is the same at any roll angle (to round-off); in a burn the misaligned thrust
    # turns with the body, and it is not.
    rolled = dynamics.non_rolling_field(t, y_n.at[13].add(1.0), args)
    difference = float(jnp.max(jnp.abs(rolled - f_n)))
    if phase.motor_state == "burning":
        assert difference > 1e-3
    else:
        assert difference < 1e-9 * scale.max()


def test_frame_option_is_validated():
    with pytest.raises(ValueError, match="SolverOptions.frame = 'rolling'"):
        rj.SolverOptions(frame="rolling")


@pytest.fixture(scope="module")
def grid_subset():
    """The spinning cells of the paper grid (the spin sets the body form's step) and the
    non-spinning corner, 4 misalignment draws (σ = 0.1°) each, release at 100 s."""
    mission = paper.paper_mission()
    cants = np.radians([[0.0, 0.0], [0.5, 0.1], [0.5, 0.5]])
    rng = np.random.default_rng(0)
    phi = rng.normal(0.0, math.radians(0.1), (4, 2))
    theta = rng.normal(0.0, math.radians(0.1), (4, 2))
    draws = batch.misalignment_draws(mission, phi, theta)
    cells = batch.cant_grid(mission, cants)

    def fly(frame):
        options = batch.BatchOptions(
            solver=rj.SolverOptions(rtol=1e-8, atol=1e-8, max_steps=100_000, frame=frame),
            block_size=4,
            progress=False,
        )
        return batch.run_batch(mission, draws, cells, options)

    return (
        fly("body"),
        fly("non_rolling"),
        lambda options: batch.run_batch(mission, draws, cells, options),
    )


def test_release_points_agree_on_the_paper_grid_subset(grid_subset):
    body, non_rolling, _ = grid_subset
    assert bool(body.success.all()) and bool(non_rolling.success.all())
    gap = np.linalg.norm(
        np.asarray(non_rolling.release_position) - np.asarray(body.release_position), axis=-1
    )
    print("largest release-point gap (m):", gap.max())
    # The forms are one ODE (agreement 0.12 mm over the whole grid at Dopri8 1e-10,
    # benchmarks/bench_frame.py); what separates them here is each one's Tsit5 1e-8 error,
    # measured 7.5 mm. 0.1 m is ten times inside the 1 m.
    assert gap.max() < 0.1, gap
    # The point of the formulation: in the fast-spinning cell the body form's steps are set by
    # the spin, the non-rolling form's are not.
    body_steps = np.asarray(body.block_steps[:, 0])
    rolling_steps = np.asarray(non_rolling.block_steps[:, 0])
    assert rolling_steps[2] < 0.7 * body_steps[2], (body_steps, rolling_steps)


def test_batch_default_is_within_its_accuracy_on_the_paper_grid_subset(grid_subset):
    """The batch default (Tsit5 burns, Bosh3 coasts, a PI controller, 3e-5) against the Tsit5
    1e-8 solve (itself within 7.5 mm, above)."""
    body, _, fly = grid_subset
    options = batch.BatchOptions(block_size=4, progress=False)
    assert options.solver.coast_solver == "bosh3"
    default = fly(options)
    assert bool(default.success.all())
    error = np.linalg.norm(
        np.asarray(default.release_position) - np.asarray(body.release_position), axis=-1
    )
    print("largest release-point error of the batch default (m):", error.max())
    # Measured 0.18 m here, 0.70 m at worst over the whole grid against Dopri8 1e-10
    # (benchmarks/RESULTS.md): 1 m is above both and ten times inside the 10 m.
    assert error.max() < 1.0, error
