"""The paper's dynamics validation case (Sect. 2.3.2): 70 kg, 20 kg grain near the nozzle,
2.0 s burn at 20 kN, vertical launch, no aerodynamics, a 10 N lateral force.

(a) Without the lateral force: the rocket equation with inverse-square gravity.
(b) With it: an independent discrete-particle emulation (the paper's Fig. 8), written here in
numpy/scipy, converging to our continuous variable-mass solution as the particle count grows.
"""

import jax
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rocketjax as rj
from rocketjax.studies.paper import rocket as paper

G0, RADIUS = 9.80665, 6_356_766.0
TS = np.linspace(0.0, 2.0, 201)
TIGHT = rj.SolverOptions(solver="tsit5", rtol=1e-11, atol=1e-11)


@pytest.fixture(scope="module")
def simulate_jit():
    return jax.jit(
        lambda mission, options=TIGHT: rj.simulate(mission, TS, options), static_argnums=1
    )


@pytest.fixture(scope="module")
def lateral_flight(simulate_jit):
    return simulate_jit(paper.validation_mission())


def _g(h):
    return G0 * (RADIUS / (RADIUS + h)) ** 2


def test_rocket_equation_with_inverse_square_gravity(simulate_jit):
    flight = simulate_jit(paper.validation_mission(lateral_force=0.0))
    flight.check()
    thrust, mdot, m0 = 20_000.0, 10.0, 70.0
    u = thrust / mdot

    # v = u ln(m0/m) - ∫ g(h(t)) dt, with h from the same ODE: integrate only the gravity
    # integral and the altitude (the thrust part is closed form).
    def rhs(t, y):
        h, gravity_integral = y
        v = u * np.log(m0 / (m0 - mdot * t)) - gravity_integral
        return [v, _g(h)]

    ref = solve_ivp(rhs, (0, 2.0), [0.0, 0.0], t_eval=TS, rtol=1e-13, atol=1e-12, method="DOP853")
    h_ref = ref.y[0]
    v_ref = u * np.log(m0 / (m0 - mdot * TS)) - ref.y[1]
    # Speed and altitude of a body-fixed point (the initial centre of mass c0: its altitude
    # starts at 0 like the reference); the current centre of mass drifts forward in the body.
    state = np.asarray(flight.state)
    altitude_c0 = state[0, 2] - state[:, 2]  # nose tip and c0 move together (no rotation)
    speed = np.linalg.norm(state[:, 3:6], axis=1)
    np.testing.assert_allclose(speed[1:], v_ref[1:], rtol=1e-6)
    np.testing.assert_allclose(altitude_c0[5:], h_ref[5:], rtol=1e-6)
    assert np.max(np.abs(state[:, 0:2])) < 1e-9  # no lateral motion without the lateral force


# --- the discrete-particle emulation --------------------------------------------------------


def _rotation(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def particle_emulation(n_particles, t_end=2.0, lateral=10.0):
    """Rigid body of dry structure + N grain particles (concentric annuli of equal mass, shed
    from the inside out like the radial burn) at the grain centre. Particle j leaves at
    (j - 1/2) T / N with the velocity of its attachment point (no impulse on the rocket); the
    20 kN thrust acts along the axis, the 10 N lateral force along z_b at the initial centre of
    mass. Returns (t, nose position G, nose velocity G, omega_b) at the TS grid."""
    dry, dry_centre, length, body_radius = 50.0, 0.9, 2.0, 0.1
    grain_station, grain_r, grain_l, propellant = 1.9, 0.04, 0.1, 20.0
    dm = propellant / n_particles
    dry_ixx = 0.5 * dry * body_radius**2
    dry_iyy = dry * (3 * body_radius**2 + length**2) / 12
    radii2 = grain_r**2 * np.arange(n_particles + 1) / n_particles  # annulus boundaries
    centre0 = (dry * dry_centre + propellant * grain_station) / (dry + propellant)

    def body(k_left):
        """Mass, centre station and inertia about the centre with k_left particles left."""
        m_grain = k_left * dm
        mass = dry + m_grain
        centre = (dry * dry_centre + m_grain * grain_station) / mass
        # remaining annuli are the outer k_left ones
        r2a, r2b = radii2[n_particles - k_left : -1], radii2[n_particles - k_left + 1 :]
        g_ixx = np.sum(0.5 * dm * (r2a + r2b))
        g_iyy = np.sum(dm * (3 * (r2a + r2b) + grain_l**2) / 12)
        ixx = dry_ixx + g_ixx
        iyy = (
            dry_iyy
            + dry * (dry_centre - centre) ** 2
            + g_iyy
            + m_grain * (grain_station - centre) ** 2
        )
        return mass, centre, np.diag([ixx, iyy, iyy])

    def rhs(t, y, k_left):
        mass, centre, inertia = body(k_left)
        v, q, w = y[3:6], y[6:10], y[10:13]
        rot = _rotation(q)
        arm_load = np.array([centre - centre0, 0.0, 0.0])  # load point rel. to centre
        force_b = np.array([20_000.0, 0.0, lateral])
        moment = np.cross(arm_load, np.array([0.0, 0.0, lateral]))
        w_dot = np.linalg.solve(inertia, moment - np.cross(w, inertia @ w))
        nose = np.array([centre, 0.0, 0.0])  # nose rel. to centre, body axes
        centre_position = y[0:3] - rot @ nose
        g = np.array([0.0, 0.0, _g(-centre_position[2])])
        a_nose = rot @ (force_b / mass + np.cross(w_dot, nose) + np.cross(w, np.cross(w, nose)))
        a_nose = a_nose + g
        qw, qx, qy, qz = q
        omega_q = np.array([0.0, *w])
        q_dot = 0.5 * np.array(
            [
                qw * omega_q[0] - qx * omega_q[1] - qy * omega_q[2] - qz * omega_q[3],
                qw * omega_q[1] + qx * omega_q[0] + qy * omega_q[3] - qz * omega_q[2],
                qw * omega_q[2] - qx * omega_q[3] + qy * omega_q[0] + qz * omega_q[1],
                qw * omega_q[3] + qx * omega_q[2] - qy * omega_q[1] + qz * omega_q[0],
            ]
        )
        return np.concatenate([v, a_nose, q_dot, w_dot])

    # vertical: x_b = -z_G; pitch 90 deg about y
    q0 = np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])
    rot0 = _rotation(q0)
    y = np.concatenate([rot0 @ np.array([centre0, 0.0, 0.0]), np.zeros(3), q0, np.zeros(3)])
    release = (np.arange(1, n_particles + 1) - 0.5) * t_end / n_particles
    edges = np.concatenate([[0.0], release, [t_end]])
    out = np.full((TS.size, 13), np.nan)
    for j in range(edges.size - 1):
        a, b = edges[j], edges[j + 1]
        inside = (TS >= a) & (TS <= b)
        sol = solve_ivp(
            rhs,
            (a, b),
            y,
            args=(n_particles - j,),
            t_eval=TS[inside],
            rtol=1e-12,
            atol=1e-12,
            method="DOP853",
        )
        out[inside] = sol.y.T
        y = solve_ivp(
            rhs, (a, b), y, args=(n_particles - j,), rtol=1e-12, atol=1e-12, method="DOP853"
        ).y[:, -1]
    return out


def test_particle_emulation_converges_to_variable_mass_model(lateral_flight):
    lateral_flight.check()
    ours = np.asarray(lateral_flight.state)
    lateral_ours = ours[-1, 0]
    assert abs(lateral_ours) > 1.0  # the 10 N load must curve the path measurably (metres)
    errors = {}
    for n in (10, 40, 160):
        emulated = particle_emulation(n)
        errors[n] = {
            "lateral_position_m": np.max(np.abs(emulated[:, 0] - ours[:, 0])),
            "lateral_velocity_m_s": np.max(np.abs(emulated[:, 3] - ours[:, 3])),
            "pitch_rate_rad_s": np.max(np.abs(emulated[:, 11] - ours[:, 11])),
        }
    print("particle emulation vs continuous model, max difference over 0-2 s:", errors)
    for key in errors[10]:
        e10, e40, e160 = errors[10][key], errors[40][key], errors[160][key]
        # Mid-interval shedding makes the piecewise-constant mass error zero-mean, so the
        # difference falls ~N^-2 (16x per 4x particles); require at least N^-1 (4x) per step.
        assert e40 < e10 / 4 and e160 < e40 / 4, (key, e10, e40, e160)
    # At N = 160 the emulation agrees with the continuous model to < 0.1 % of the deflection.
    assert errors[160]["lateral_position_m"] < 1e-3 * abs(lateral_ours)


def test_kvaerno5_and_tsit5_agree(lateral_flight):
    options = rj.SolverOptions(solver="kvaerno5", rtol=1e-9, atol=1e-9)
    stiff = jax.jit(lambda m: rj.simulate(m, TS, options))(paper.validation_mission())
    stiff.check()
    ours = np.asarray(lateral_flight.state)
    theirs = np.asarray(stiff.state)
    # Both solve the same ODE; at rtol 1e-9 each is within ~1e-8 of the truth, so the states
    # agree to 1e-7 relative to their scale (position ~620 m, velocity ~650 m/s).
    np.testing.assert_allclose(theirs[:, 0:3], ours[:, 0:3], atol=1e-7 * 620)
    np.testing.assert_allclose(theirs[:, 3:6], ours[:, 3:6], atol=1e-7 * 650)
    np.testing.assert_allclose(theirs[:, 10:13], ours[:, 10:13], atol=1e-7)


def test_quaternion_norm_stays_one(lateral_flight):
    norms = np.linalg.norm(np.asarray(lateral_flight.state)[:, 6:10], axis=1)
    assert np.max(np.abs(norms - 1)) < 1e-10
