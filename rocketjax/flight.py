"""Phase-wise integration of a mission with diffrax, and the ``Flight`` result.

Each phase of ``Mission.phases()`` (burn, coast attached, separation and configuration switch,
coast, next burn, ..., coast to release) is one ``diffrax.diffeqsolve`` between its event times,
so no discontinuity falls inside a step (the loop is ``phases.integrate_block``). Solves run
with ``throw=False``: a phase that fails (for example by reaching ``max_steps``) is reported in
``Flight.phase_success`` / ``Flight.phase_result`` (``Flight.check()`` raises from Python), and
the later phases are masked to NaN, so a failure is never silent.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jaxtyping import Array, Bool, Float, Int

from . import quaternion
from .dynamics import FRAMES, GROUND_TOLERANCE, outputs
from .mission import Mission
from .phases import integrate_block

SOLVERS = ("tsit5", "dopri5", "dopri8", "bosh3", "kvaerno5")


class SolverOptions(eqx.Module):
    """Integrator choice. ``solver``: "tsit5" (explicit 5(4), the default), "dopri5", "dopri8",
    "bosh3" (explicit 3(2), Bogacki-Shampine), or "kvaerno5" (stiff ESDIRK, like the paper's
    GSTIFF; uses an optimistix Newton root finder, because diffrax 0.7's default VeryChord fails on
    this problem). Adaptive PID step control with ``rtol``/``atol`` unless ``fixed_step`` (s) is
    given. ``max_steps`` is per phase;
    ``checkpoints`` sets the reverse-mode checkpoint count per phase (see ``make_adjoint``).
    ``frame`` is the state formulation integrated: "non_rolling" (the default: a frame that
    follows the axis but not the roll, with the roll angle as a state,
    ``dynamics.non_rolling_field``; the same equations as the body form, without the spin
    setting the step size where the loads do not depend on the roll) or "body" (body-frame
    rates and attitude, ``dynamics.vector_field``). On the paper grid the two agree to 0.28 mm
    at Dopri8 1e-10 (``benchmarks/bench_frame.py``). ``pcoeff``/``icoeff``: the step-size
    controller's proportional and integral coefficients (``diffrax.PIDController``; the default
    0, 1 is the classic integral controller; a PI controller such as 0.4, 0.3 damps the step-size
    oscillation where the steps are held by the explicit method's stability, as in this
    problem's weakly damped pitching, ``benchmarks/RESULTS.md``). ``coast_solver``: the
    method of the phases with the motor off (default ``None``: ``solver``); their steps are held
    by the explicit method's stability on the pitching, where Bosh3 needs ~36 % fewer field
    evaluations than Tsit5 per second of flight (``benchmarks/RESULTS.md``)."""

    solver: str = eqx.field(static=True, default="tsit5")
    rtol: float = eqx.field(static=True, default=1e-8)
    atol: float = eqx.field(static=True, default=1e-8)
    max_steps: int = eqx.field(static=True, default=100_000)
    fixed_step: float | None = eqx.field(static=True, default=None)
    checkpoints: int | None = eqx.field(static=True, default=None)
    forward_mode: bool = eqx.field(static=True, default=False)
    frame: str = eqx.field(static=True, default="non_rolling")
    pcoeff: float = eqx.field(static=True, default=0.0)
    icoeff: float = eqx.field(static=True, default=1.0)
    coast_solver: str | None = eqx.field(static=True, default=None)

    def __check_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"SolverOptions.solver = {self.solver!r}; allowed: {SOLVERS}")
        if self.coast_solver is not None and self.coast_solver not in SOLVERS:
            raise ValueError(
                f"SolverOptions.coast_solver = {self.coast_solver!r}; allowed: None or {SOLVERS}"
            )
        if self.frame not in FRAMES:
            raise ValueError(f"SolverOptions.frame = {self.frame!r}; allowed: {FRAMES}")
        for name in ("rtol", "atol"):
            value = getattr(self, name)
            if not 0 < value < 1:
                raise ValueError(f"SolverOptions.{name} = {value}; allowed range (0, 1)")
        if self.max_steps < 1:
            raise ValueError(f"SolverOptions.max_steps = {self.max_steps}; must be >= 1")
        if not 0 <= self.pcoeff <= 1:
            raise ValueError(f"SolverOptions.pcoeff = {self.pcoeff}; allowed range [0, 1]")
        # without an integral term the error is not driven to the tolerance
        if not 0 < self.icoeff <= 1:
            raise ValueError(f"SolverOptions.icoeff = {self.icoeff}; allowed range (0, 1]")
        if self.fixed_step is not None and not self.fixed_step > 0:
            raise ValueError(f"SolverOptions.fixed_step = {self.fixed_step} s; must be > 0")

    def make_solver(self, motor_state: str = "burning"):
        """The diffrax solver of a phase whose motor is in ``motor_state`` (``PhaseSpec``)."""
        name = self.solver
        if motor_state != "burning" and self.coast_solver is not None:
            name = self.coast_solver
        if name == "tsit5":
            return diffrax.Tsit5()
        if name == "dopri5":
            return diffrax.Dopri5()
        if name == "dopri8":
            return diffrax.Dopri8()
        if name == "bosh3":
            return diffrax.Bosh3()
        newton = optx.Newton(rtol=1e-2 * self.rtol, atol=1e-2 * self.atol)
        return diffrax.Kvaerno5(root_finder=newton)

    def make_adjoint(self):
        """Reverse-mode adjoint: recursive checkpointing; ``checkpoints`` (per phase) trades
        memory for recomputation (None: equinox's default, ~sqrt(2 max_steps) per phase).
        ``forward_mode=True`` gives ``diffrax.ForwardMode`` instead, for ``jax.jvp``/``jacfwd``
        (cheaper than reverse mode for a few parameters such as two cant angles)."""
        if self.forward_mode:
            return diffrax.ForwardMode()
        return diffrax.RecursiveCheckpointAdjoint(checkpoints=self.checkpoints)

    def make_controller(self, norm=None):
        """The step-size controller: constant steps (``fixed_step``), else PID control with
        ``rtol``/``atol``, ``pcoeff``/``icoeff`` and the error ``norm`` (default diffrax's RMS
        norm)."""
        if self.fixed_step is not None:
            return diffrax.ConstantStepSize()
        extra = {} if norm is None else {"norm": norm}
        return diffrax.PIDController(
            rtol=self.rtol, atol=self.atol, pcoeff=self.pcoeff, icoeff=self.icoeff, **extra
        )


class Flight(eqx.Module):
    """Time histories at the requested times ``ts`` and the solver status of every phase.

    Frames: G is the ground frame (x_G downrange, y_G right, z_G down, origin at the launch point),
    b the body frame (x_b toward the nose). ``position_G`` is the current centre of mass;
    ``velocity_G`` the velocity of the body point at the centre of mass (it differs from
    d position_G/dt by the drift of the centre of mass inside the burning rocket, < 0.2 m/s).
    """

    ts: Float[Array, " n"]
    state: Float[Array, "n 13"]
    position_G: Float[Array, "n 3"]
    velocity_G: Float[Array, "n 3"]
    quaternion: Float[Array, "n 4"]
    omega_b: Float[Array, "n 3"]
    mass: Float[Array, " n"]
    centre_of_mass: Float[Array, " n"]
    altitude: Float[Array, " n"]
    speed: Float[Array, " n"]
    alpha: Float[Array, " n"]
    mach: Float[Array, " n"]
    dynamic_pressure: Float[Array, " n"]
    phase_names: tuple = eqx.field(static=True)
    phase_t0: Float[Array, " p"]
    phase_t1: Float[Array, " p"]
    phase_result: Int[Array, " p"]
    phase_success: Bool[Array, " p"]
    phase_steps: Int[Array, " p"]
    phase_end_state: Float[Array, "p 13"]
    #: Where the solve stopped at the ground event (the end of the step in which the vehicle
    #: went below the ground; NaN if it never did): time (s), centre-of-mass position and
    #: velocity in G. The samples after it are NaN, so this is the bracket's lower-ground end
    #: when no sample falls between the contact and it (``flight_summary.ground_impact``).
    ground_event_t: Float[Array, ""]
    ground_event_position_G: Float[Array, " 3"]
    ground_event_velocity_G: Float[Array, " 3"]

    @property
    def succeeded(self):
        """True where every phase succeeded (shape = batch shape)."""
        return jnp.all(self.phase_success, axis=-1)

    @property
    def euler_angles(self):
        """(yaw, pitch, roll) 3-2-1 Euler angles, rad (outputs only: singular at pitch ±90°)."""
        return quaternion.to_euler(self.quaternion)

    @property
    def num_steps(self):
        return jnp.sum(self.phase_steps, axis=-1)

    def check(self):
        """Raise ``RuntimeError`` naming the failed phases and why (call outside jit)."""
        n_phases = len(self.phase_names)
        success = np.asarray(self.phase_success).reshape(-1, n_phases)
        if success.all():
            return self
        codes = np.asarray(self.phase_result).reshape(-1, n_phases)
        members, phases = np.nonzero(~success)
        reasons = sorted(
            {
                f"{self.phase_names[p]}: {_result_message(codes[m, p])}"
                for m, p in zip(members, phases, strict=True)
            }
        )
        raise RuntimeError(
            f"integration failed for {len(set(members.tolist()))} of {success.shape[0]} "
            "trajectories; " + "; ".join(reasons)
        )


def _result_message(code: int) -> str:
    if code < 0:
        return "not integrated because an earlier phase failed"
    names = list(diffrax.RESULTS._name_to_item)
    name = names[code] if 0 <= code < len(names) else f"code {code}"
    return name.replace("_", " ")


def simulate(mission: Mission, ts, options: SolverOptions | None = None) -> Flight:
    """Fly ``mission`` and sample the flight at times ``ts`` (s, non-decreasing, within
    [0, release_time]). Pure and traceable: wrap in ``jax.jit``, ``jax.vmap``, ``jax.grad``.
    The phases are integrated by the one phase loop, ``phases.integrate_block``, as a block of
    one member."""
    options = SolverOptions() if options is None else options
    # ts stays a numpy array (not traced) into the phase loop, which checks it in Python
    phases, records = integrate_block(mission, None, 1, options, ts=ts)
    ts = jnp.asarray(ts, dtype=float)
    starts = jnp.stack([r.t0[0] for r in records])
    ends = jnp.stack([r.t1[0] for r in records])
    # Each time belongs to the last phase that has started by then (so a state exactly at a
    # separation is reported in the new configuration).
    which = jnp.clip(jnp.sum(ts[:, None] >= starts[None, :], axis=1) - 1, 0, len(phases) - 1)
    state = jnp.zeros((ts.shape[0], 13))
    derived = None
    for index, (phase, record) in enumerate(zip(phases, records, strict=True)):
        ys = record.history[:, 0]
        phase_outputs = jax.vmap(lambda t, y, phase=phase: outputs(t, y, mission, phase))(
            jnp.clip(ts, phase.t0, phase.t1), ys
        )
        mask = which == index
        state = jnp.where(mask[:, None], ys, state)
        if derived is None:
            derived = phase_outputs
        else:
            derived = jax.tree.map(
                lambda new, old, mask=mask: jnp.where(
                    mask.reshape(mask.shape + (1,) * (new.ndim - 1)), new, old
                ),
                phase_outputs,
                derived,
            )
    # The flight ends at ground contact: times after the first one with the centre of mass
    # below the ground (kept to locate the contact; the solver's last step overshoots it) are not
    # part of it, and are NaN.
    below = derived["altitude"] < -GROUND_TOLERANCE
    after = jnp.cumsum(below) - below > 0
    derived = jax.tree.map(
        lambda x: jnp.where(after.reshape(after.shape + (1,) * (x.ndim - 1)), jnp.nan, x),
        derived,
    )
    state = jnp.where(after[:, None], jnp.nan, state)
    # the state where the solve stopped at the ground event (the first phase that landed)
    event_t, event_position, event_velocity = jnp.nan, jnp.full(3, jnp.nan), jnp.full(3, jnp.nan)
    was_landed = jnp.asarray(False)
    for phase, record in zip(phases, records, strict=True):
        t_end, y_end = jnp.ravel(record.t_end)[0], record.end_state[0]
        end = outputs(jnp.clip(t_end, phase.t0, phase.t1), y_end, mission, phase)
        landed = jnp.ravel(record.landed)[0]
        first = landed & ~was_landed
        event_t = jnp.where(first, t_end, event_t)
        event_position = jnp.where(first, end["position_G"], event_position)
        event_velocity = jnp.where(first, end["velocity_G"], event_velocity)
        was_landed = was_landed | landed
    return Flight(
        ts=ts,
        state=state,
        phase_names=tuple(p.name for p in phases),
        phase_t0=starts,
        phase_t1=ends,
        phase_result=jnp.stack([r.result for r in records]),
        phase_success=jnp.stack([r.success for r in records]),
        phase_steps=jnp.stack([r.steps for r in records]),
        phase_end_state=jnp.stack([r.end_state[0] for r in records]),
        ground_event_t=event_t,
        ground_event_position_G=event_position,
        ground_event_velocity_G=event_velocity,
        **derived,
    )
