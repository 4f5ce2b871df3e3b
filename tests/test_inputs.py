"""Bad input raises at construction, naming the field, its value and the allowed range."""

import math

import diffrax
import jax.numpy as jnp
import numpy as np
import pytest

import rocketjax as rj
from rocketjax.studies.paper import rocket as paper


def _motor(**overrides):
    kwargs = dict(
        thrust=5950.0,
        burn_time=4.6,
        specific_impulse=190.0,
        propellant_mass=14.7,
        grain_station=2.0,
        grain_length=1.5,
        grain_outer_radius=0.055,
        grain_inner_radius=0.035,
        nozzle_exit_station=3.0,
    )
    kwargs.update(overrides)
    return rj.SolidMotor(**kwargs)


def _fin(**overrides):
    kwargs = dict(
        count=4,
        span=0.15,
        root_chord=0.15,
        tip_chord=0.15,
        leading_edge_sweep=math.radians(45),
        leading_edge_station=2.65,
    )
    kwargs.update(overrides)
    return rj.FinSet(**kwargs)


@pytest.mark.parametrize(
    "make, pattern",
    [
        (
            lambda: _motor(burn_time=0.0),
            r"SolidMotor\.burn_time = 0\.0 s is outside .*\(0\.0, inf",
        ),
        (lambda: _motor(burn_time=-1.0), r"SolidMotor\.burn_time = -1\.0"),
        (lambda: _motor(thrust=-5.0), r"SolidMotor\.thrust = -5\.0 N"),
        (lambda: _motor(propellant_mass=0.0), r"SolidMotor\.propellant_mass = 0\.0 kg"),
        (lambda: _motor(specific_impulse=250.0), r"specific_impulse = 250\.0 s is inconsistent"),
        (lambda: _motor(grain_inner_radius=0.06), r"grain_inner_radius = 0\.06 m must be less"),
        (lambda: _motor(nozzle_exit_station=1.0), r"nozzle_exit_station = 1\.0 m must be >="),
        (lambda: _motor(thrust_misalignment=math.radians(11)), r"thrust_misalignment = 0\.19"),
        (lambda: _fin(root_chord=-0.1), r"FinSet\.root_chord = -0\.1 m is outside"),
        (lambda: _fin(tip_chord=-0.01), r"FinSet\.tip_chord = -0\.01 m"),
        (lambda: _fin(span=0.0), r"FinSet\.span = 0\.0 m"),
        (lambda: _fin(thickness=0.2), r"FinSet\.thickness = 0\.2 m is outside .*0\.15\)"),
        (lambda: _fin(count=2), r"FinSet\.count = 2"),
        (lambda: rj.NoseCone(0.5, 0.12, "parabolic"), r"NoseCone\.shape = 'parabolic'"),
        (lambda: rj.Cylinder(-1.0, 0.1), r"Cylinder\.length = -1\.0 m"),
        (lambda: rj.Launch(elevation=math.radians(95)), r"Launch\.elevation = 1\.65"),
        (lambda: rj.Timeline([-1.0], [0.0], 100.0), r"Timeline\.ignition_delays = \[-1\.0\] s"),
        (lambda: rj.SolverOptions(solver="euler"), r"SolverOptions\.solver = 'euler'"),
        (lambda: rj.SolverOptions(rtol=0.0), r"SolverOptions\.rtol = 0\.0"),
        (lambda: rj.SolverOptions(pcoeff=1.5), r"SolverOptions\.pcoeff = 1\.5; allowed"),
        (lambda: rj.SolverOptions(icoeff=-0.1), r"SolverOptions\.icoeff = -0\.1; allowed"),
        (lambda: rj.SolverOptions(icoeff=0.0), r"SolverOptions\.icoeff = 0\.0; allowed range \(0"),
        (lambda: rj.SolverOptions(coast_solver="rk4"), r"SolverOptions\.coast_solver = 'rk4'"),
    ],
)
def test_bad_component_input_raises(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_bad_stage_masses_raise():
    motor = _motor()
    with pytest.raises(ValueError, match=r"Stage\[s2\]\.mass = -3\.0 kg"):
        rj.Stage(
            mass=-3.0,
            structure_centre_of_mass=1.4,
            structure_inertia=[0.1, 10.0],
            motor=motor,
            name="s2",
        )
    with pytest.raises(ValueError, match=r"propellant_mass = 14\.7 kg must be less than .*mass"):
        rj.Stage(
            mass=10.0,
            structure_centre_of_mass=1.4,
            structure_inertia=[0.1, 10.0],
            motor=motor,
            name="s2",
        )
    with pytest.raises(ValueError, match="triangle inequality"):
        rj.Stage(
            mass=37.0,
            structure_centre_of_mass=1.4,
            structure_inertia=[30.0, 10.0],
            motor=motor,
            name="s2",
        )
    with pytest.raises(ValueError, match="symmetric positive definite"):
        rj.Stage(
            mass=37.0,
            structure_centre_of_mass=1.4,
            structure_inertia=[0.1, -10.0],
            motor=motor,
            name="s2",
        )


def test_fin_cants_are_checked_per_stage():
    good = paper.paper_rocket()
    stage2 = good.stages[1]
    kwargs = dict(
        mass=stage2.mass,
        structure_centre_of_mass=1.4,
        structure_inertia=stage2.structure_inertia,
        motor=stage2.motor,
        sections=stage2.sections,
        fin_sets=stage2.fin_sets,
        name="s2",
    )
    with pytest.raises(ValueError, match=r"Stage\[s2\]\.fin_cants = \[0\.183.* \[-0\.174"):
        rj.Stage(**kwargs, fin_cants=[math.radians(10.5)])
    with pytest.raises(ValueError, match=r"fin_cants has shape \(2,\); .* must be \(1,\)"):
        rj.Stage(**kwargs, fin_cants=[0.0, 0.0])
    assert rj.Stage(**kwargs).fin_cants.shape == (1,)  # default: no cant


def test_inconsistent_layout_raises():
    good = paper.paper_rocket()
    stage2 = good.stages[1]
    bad_fin = rj.Stage(
        mass=stage2.mass,
        structure_centre_of_mass=1.4,
        structure_inertia=stage2.structure_inertia,
        motor=stage2.motor,
        sections=stage2.sections,
        fin_sets=(_fin(leading_edge_station=3.5),),
    )
    with pytest.raises(ValueError, match=r"fin_sets\[0\]\.leading_edge_station = 3\.5 m lies"):
        rj.Rocket((good.stages[0], bad_fin))
    mismatched = rj.Stage(
        mass=stage2.mass,
        structure_centre_of_mass=1.4,
        structure_inertia=stage2.structure_inertia,
        motor=stage2.motor,
        sections=(rj.NoseCone(0.5, 0.12), rj.Cylinder(2.5, 0.13)),
    )
    with pytest.raises(ValueError, match="fore diameter 0.13 m does not match"):
        rj.Rocket((good.stages[0], mismatched))
    with pytest.raises(ValueError, match="release_time = 1.0 s must be >="):
        rj.Mission(rocket=good, timeline=rj.Timeline([18.0], [0.0], 1.0))


def test_copies_with_new_cant_or_misalignment_are_checked():
    # equinox.tree_at skips __check_init__, so the copy helpers check concrete values themselves
    rocket = paper.paper_rocket()
    with pytest.raises(ValueError, match=r"Rocket\.with_cant\.cant_angles = \[1\.74.* \[-0\.174"):
        rocket.with_cant([math.radians(100.0), 0.0])
    with pytest.raises(ValueError, match=r"cant_angles has shape \(3,\); .* must be \(2,\)"):
        rocket.with_cant([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"with_misalignment\(stage=0\)\.angle = 0\.52"):
        rocket.with_misalignment(0, math.radians(30.0), 0.0)
    with pytest.raises(ValueError, match=r"with_misalignment\(stage=1\)\.azimuth = inf"):
        rocket.with_misalignment(1, 0.0, math.inf)
    # inside jax transformations the values are tracers and pass (the boundary checked them)
    import jax

    cant = jax.jit(lambda c: rocket.with_cant(c).cant_angles())(jnp.array([0.01, 0.02]))
    np.testing.assert_allclose(cant, [0.01, 0.02])
    slope = jax.grad(lambda c1: rocket.with_cant([c1, 0.0]).cant_angles()[0])(0.01)
    assert slope == 1.0


def test_run_batch_checks_its_arrays_before_compiling():
    from rocketjax.montecarlo.batch import cant_grid, misalignment_draws, run_batch

    mission = paper.paper_mission()
    zeros = np.zeros((2, 2))
    with pytest.raises(ValueError, match=r"cant grid\.cants = \[\[nan, 0\.0\]\]"):
        cant_grid(mission, [[math.nan, 0.0]])
    with pytest.raises(ValueError, match=r"cant grid has shape \(1, 3\); expected \(cells, 2\)"):
        cant_grid(mission, [[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"phi has shape \(2, 3\); expected \(draws, 2\)"):
        misalignment_draws(mission, np.zeros((2, 3)), np.zeros((2, 3)))
    # drawn values are range-checked at the batch's boundary, naming the leaf
    too_large = misalignment_draws(mission, np.full((2, 2), 0.5), zeros)
    with pytest.raises(
        ValueError, match=r"stages\[0\]\.motor\.thrust_misalignment\.draws = .* \[-0\.174"
    ):
        run_batch(mission, too_large, cant_grid(mission, [[0.0, 0.0]]))


def test_solver_options_build_the_step_size_controller_they_name():
    norm = lambda error: 0.0  # noqa: E731
    options = rj.SolverOptions(rtol=1e-6, atol=1e-7, pcoeff=0.4, icoeff=0.3)
    controller = options.make_controller(norm=norm)
    assert isinstance(controller, diffrax.PIDController)
    assert (controller.rtol, controller.atol) == (1e-6, 1e-7)
    assert (controller.pcoeff, controller.icoeff, controller.norm) == (0.4, 0.3, norm)
    fixed = rj.SolverOptions(fixed_step=0.01).make_controller(norm=norm)
    assert isinstance(fixed, diffrax.ConstantStepSize)


def test_solver_options_give_the_coasts_their_own_method():
    options = rj.SolverOptions(solver="dopri5", coast_solver="bosh3")
    assert isinstance(options.make_solver("burning"), diffrax.Dopri5)
    for motor_state in ("full", "empty"):
        assert isinstance(options.make_solver(motor_state), diffrax.Bosh3)
    assert isinstance(rj.SolverOptions().make_solver("empty"), diffrax.Tsit5)
