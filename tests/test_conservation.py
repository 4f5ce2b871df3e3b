"""Torque-free coast: rotational kinetic energy and angular momentum are conserved.

A spinning (65 rad/s), nutating rocket coasts for 100 s with no aerodynamics and no thrust.
Gravity acts at the centre of mass, so it exerts no moment: the rotational motion is torque-free.
The right-hand side integrated is the simulator's own ``dynamics.vector_field``.
"""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from rocketjax import quaternion
from rocketjax.dynamics import phase_mass_properties, vector_field
from rocketjax.mission import PhaseSpec
from rocketjax.studies.paper.rocket import validation_mission


def test_torque_free_coast_conserves_energy_and_momentum():
    mission = validation_mission(lateral_force=0.0)
    mission = type(mission)(
        rocket=mission.rocket, timeline=mission.timeline, launch=mission.launch
    )
    coast = PhaseSpec("coast", 0, "empty", jnp.asarray(0.0), jnp.asarray(100.0), jnp.asarray(0.0))
    omega0 = jnp.array([65.0, 0.4, -0.2])  # spin plus a small transverse rate (nutation)
    q0 = quaternion.from_euler(0.3, 1.2, 0.1)
    y0 = jnp.concatenate([jnp.zeros(3), jnp.array([10.0, 0.0, -300.0]), q0, omega0])
    ts = jnp.linspace(0.0, 100.0, 101)

    @jax.jit
    def solve(y0):
        return diffrax.diffeqsolve(
            diffrax.ODETerm(vector_field),
            diffrax.Tsit5(),
            0.0,
            100.0,
            None,
            y0,
            args=(mission, coast),
            saveat=diffrax.SaveAt(ts=ts),
            stepsize_controller=diffrax.PIDController(rtol=1e-13, atol=1e-13),
            max_steps=2_000_000,
        )

    solution = solve(y0)
    inertia = np.asarray(phase_mass_properties(mission, coast, 0.0)[0].inertia)
    assert inertia[0, 0] < inertia[1, 1] / 10  # a slender body: the nutation is real
    omega = np.asarray(solution.ys[:, 10:13])
    rotation = np.asarray(quaternion.to_matrix(solution.ys[:, 6:10]))
    energy = 0.5 * np.einsum("ni,ij,nj->n", omega, inertia, omega)
    momentum = np.einsum("nij,jk,nk->ni", rotation, inertia, omega)
    energy_error = np.max(np.abs(energy / energy[0] - 1))
    momentum_error = np.max(np.linalg.norm(momentum - momentum[0], axis=1)) / np.linalg.norm(
        momentum[0]
    )
    print(
        f"steps {int(solution.stats['num_steps'])}, energy drift {energy_error:.2e}, "
        f"momentum drift {momentum_error:.2e}"
    )
    # The bound: 1e-9 relative over 100 s (about 1,000 spin revolutions).
    assert energy_error < 1e-9
    assert momentum_error < 1e-9
    # The transverse rate really precesses (nutation), it does not just sit still.
    assert np.ptp(omega[:, 1]) > 0.5
