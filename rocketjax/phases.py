"""The one phase loop: a block of flights integrated phase by phase with diffrax.

Both the single flight (``flight.simulate``, a block of one) and the batched Monte Carlo solver
(``montecarlo.batch``) call :func:`integrate_block`.

**A block** is ``B`` members that share one ODE of state (B, 13) and one adaptive step size (the
error norm is the worst member's RMS scaled error, so every member meets the tolerance). The
members' missions are ``eqx.combine(varying[i], shared)``: ``varying`` holds the leaves that differ
between members with a leading axis of size B (``None`` elsewhere); ``shared`` the rest.

**Phase time.** Each phase (burn, coast attached, configuration switch, coast, ...; see
``Mission.phases``) is integrated in a normalised time τ ∈ [0, 1], t = t0 + τ (t1 - t0), with
dy/dτ = (t1 - t0) f(t, y). Each member has its own phase start and end (a burn time or an
ignition delay may vary between members), while the block shares τ and its steps. A Runge-Kutta
step in τ is the same step in t (the method is invariant under a linear change of the time
variable), so this changes nothing but round-off for members with equal timing.

**Frame.** ``SolverOptions.frame = "non_rolling"`` integrates each phase in the non-rolling
state (14, ``dynamics.non_rolling_field``), started at roll angle 0 from the body-frame state;
everything kept (end states, samples, histories) is converted back to the body-frame state (13),
so the records do not depend on the formulation.

After a failure of any member's phase (the block's solve fails) the remaining phases are not
integrated (τ1 = 0) and the block's states are NaN from the failure on: never silently wrong.
"""

import contextlib

import diffrax
import equinox as eqx
import equinox._errors
import jax
import jax.numpy as jnp
import numpy as np

from .dynamics import (
    body_state,
    initial_state,
    non_rolling_field,
    non_rolling_state,
    outputs,
    vector_field,
)
from .mission import Mission

#: Quantities that the samples of a phase can hold (see :func:`sample_quantities`).
SAMPLE_FIELDS = (
    "t",
    "omega_x",
    "altitude",
    "x",
    "y",
    "vx",
    "vy",
    "vz",
    "speed",
    "dynamic_pressure",
    "alpha",
    "mach",
)

#: The block's solve of a phase stops at the end of the step in which every member's centre of
#: mass has gone this far below the ground (m); impacts are located at 0 m from the samples
#: (``montecarlo.outputs.Impact``).
GROUND_EVENT_DEPTH = 0.5


def member_mission(shared: Mission, varying) -> Mission:
    """The mission of one member: its varying leaves (no batch axis) over the shared ones."""
    return shared if varying is None else eqx.combine(varying, shared)


def _member_phase(mission: Mission, index: int):
    return mission.phases()[index]


def _map_members(fn, y, varying, *extra):
    axes = (0, None if varying is None else 0) + (None,) * len(extra)
    return jax.vmap(fn, in_axes=axes)(y, varying, *extra)


def _block_field(index: int, frame: str = "body"):
    """dy/dτ of the block in phase ``index``; ``args = (shared, varying)``; ``frame`` the state
    formulation (``flight.SolverOptions.frame``)."""
    field_fn = non_rolling_field if frame == "non_rolling" else vector_field

    def field(tau, y, args):
        shared, varying = args

        def member(yi, vi):
            mission = member_mission(shared, vi)
            phase = _member_phase(mission, index)
            span = phase.t1 - phase.t0
            return span * field_fn(phase.t0 + tau * span, yi, (mission, phase))

        return _map_members(member, y, varying)

    # jitted so that diffrax's five traces of the field per solve (initial step size, the step,
    # its stages) reuse one trace: tracing the paper grid's solver takes ~2 s less. XLA inlines
    # the call: the compiled solver has the same fusions and runs as fast
    # (``benchmarks/RESULTS.md``, fresh processes).
    return eqx.filter_jit(field)


def sample_quantities(t, y, mission: Mission, phase, fields: tuple):
    """The ``fields`` (names from ``SAMPLE_FIELDS``) of one state, stacked, shape (len(fields),).
    ``omega_x`` and ``t`` alone need no force evaluation."""
    cheap = {"t": t, "omega_x": y[10]}
    if all(f in cheap for f in fields):
        return jnp.stack([jnp.broadcast_to(cheap[f], ()) for f in fields])
    derived = outputs(t, y, mission, phase)
    velocity = derived["velocity_G"]
    values = dict(
        cheap,
        altitude=derived["altitude"],
        x=derived["position_G"][0],
        y=derived["position_G"][1],
        vx=velocity[0],
        vy=velocity[1],
        vz=velocity[2],
        speed=derived["speed"],
        dynamic_pressure=derived["dynamic_pressure"],
        alpha=derived["alpha"],
        mach=derived["mach"],
    )
    return jnp.stack([jnp.broadcast_to(values[f], ()) for f in fields])


def _sampler(index: int, fields: tuple, frame: str = "body"):
    def fn(tau, y, args):
        shared, varying = args

        def member(yi, vi):
            if frame == "non_rolling":
                yi = body_state(yi)
            mission = member_mission(shared, vi)
            phase = _member_phase(mission, index)
            t = phase.t0 + tau * (phase.t1 - phase.t0)
            return sample_quantities(t, yi, mission, phase, fields)

        return _map_members(member, y, varying)

    return fn


def _ground_event(depth: float):
    """Event: every member's nose tip more than ``depth`` (m) below the ground, which puts every
    centre of mass at least GROUND_EVENT_DEPTH below it (``depth`` = the vehicle's length +
    GROUND_EVENT_DEPTH). The nose tip is the state itself: no force evaluation per step."""

    def cond(t, y, args, **kwargs):  # diffrax passes t, y, args by name
        return jnp.max(-y[:, 2]) + depth

    # No root find: optimistix's closure conversion fails under shard_map, and the step that
    # crosses is enough (impacts are located from the samples; results must not depend on the
    # device count).
    return diffrax.Event(cond)


def _body_states(t, y, args):
    """Body-frame states (B, 13) of a block's non-rolling states (B, 14)."""
    return jax.vmap(body_state)(y)


#: The messages of diffrax's runtime checks of ``SaveAt.ts`` (``diffrax._integrate``).
_SAVEAT_CHECKS = ("saveat.ts must be increasing or decreasing.", "saveat.ts must lie between")


@contextlib.contextmanager
def saveat_checks_by_construction():
    """Trace ``diffrax.diffeqsolve`` without its two run-time checks of ``SaveAt.ts`` (increasing;
    within [t0, t1]), for save times that satisfy them by construction.

    Those checks are ``equinox.error_if`` host callbacks, and JAX's persistent compilation cache
    does not store an executable that holds a host callback, so with them every fresh process
    compiles the solver again (``rocketjax.compilation_cache``). The save times here are
    ``τ1 · linspace(0, 1, n)`` with τ1 the end of the span, and ``clip((ts - t0) / span, 0, τ1)``
    of times ``ts`` checked in Python (:func:`check_sample_times`): both checks hold. Only those
    two checks are dropped, by their messages, while tracing; every other ``error_if`` goes to
    equinox as usual, and errors that diffrax reports as result codes (``throw=False``) are
    unaffected. ``tests/test_compilation_cache.py`` fails if a callback is compiled into the
    block solver again (for instance after an equinox change moves this function)."""
    original = equinox._errors.branched_error_if_impl_jit

    def checked(x, pred, index, msgs, *, on_error):
        if all(m.startswith(_SAVEAT_CHECKS) for m in msgs):
            return x
        return original(x, pred, index, msgs, on_error=on_error)

    equinox._errors.branched_error_if_impl_jit = checked
    try:
        yield
    finally:
        equinox._errors.branched_error_if_impl_jit = original


def check_sample_times(ts):
    """``(ts, checked)``: sample times as floats, checked finite, one-dimensional and
    non-decreasing here (``checked`` True) unless they are traced (diffrax then checks them at
    run time)."""
    if isinstance(ts, jax.core.Tracer):
        return ts.astype(float), False
    values = np.asarray(ts, dtype=float)
    if values.ndim != 1 or np.any(np.diff(values) < 0) or not np.all(np.isfinite(values)):
        raise ValueError(f"ts must be finite, one-dimensional and non-decreasing, got {values}")
    return values, True


def _max_member_rms(y):
    return jnp.max(jnp.sqrt(jnp.mean(jnp.square(y), axis=-1)))


class PhaseRecord(eqx.Module):
    """What :func:`integrate_block` keeps of one phase (leading axis B = block members).

    ``t0``/``t1`` (B,) phase start and end (s); ``t_end`` (B,) where the solve stopped (``t1``,
    or the ground event; = ``t0`` for a phase not flown); ``end_state`` (B, 13) there;
    ``end_samples`` (B, k) the sample fields at ``t_end``; ``samples`` (n, B, k) of the
    requested fields at n evenly spaced phase times, or ``None`` (times after a ground event
    hold the end values); ``history`` (n_ts, B, 13) states at the requested times ``ts``
    (clipped into the phase; NaN after a ground event), or ``None``; ``result`` diffrax's result
    code (-1: not integrated because an earlier phase failed); ``success``; ``landed`` (the
    ground event stopped the solve); ``steps`` accepted steps."""

    t0: jax.Array
    t1: jax.Array
    t_end: jax.Array
    end_samples: jax.Array | None
    landed: jax.Array
    end_state: jax.Array
    samples: jax.Array | None
    history: jax.Array | None
    result: jax.Array
    success: jax.Array
    steps: jax.Array


def integrate_block(
    shared: Mission,
    varying,
    size: int,
    solver_options,
    samples=None,
    ts=None,
    ground: bool = True,
):
    """Integrate a block of ``size`` members through every phase.

    **Arguments:**
    - ``shared``, ``varying``: see the module docstring (``varying`` may be ``None``).
    - ``solver_options``: a ``flight.SolverOptions``.
    - ``samples``: ``None`` or a function ``phase -> (count, fields)`` (``PhaseSpec`` ->
      number of evenly spaced sample times over the phase, including both ends, and a tuple of
      ``SAMPLE_FIELDS``; count 0 for none).
    - ``ts``: optional shared sample times (s) for state histories (the single flight).
    - ``ground``: stop at ground contact (a phase's solve ends with the step in which every
      member's centre of mass has gone ``GROUND_EVENT_DEPTH`` below the ground; later phases are
      not flown). Members that
      land earlier fly on below the ground until frozen (``dynamics.FREEZE_HEIGHTS``).

    **Returns:** ``(phases, records)``: the static phase list of the first member's mission and
    one :class:`PhaseRecord` per phase.
    """
    first = member_mission(
        shared, None if varying is None else jax.tree.map(lambda x: x[0], varying)
    )
    phase_specs = first.phases()
    checked = True
    if ts is not None:
        ts, checked = check_sample_times(ts)
    tracing = saveat_checks_by_construction if checked else contextlib.nullcontext
    # static geometry: the full stack's length, m
    length = sum(float(s.length) for s in first.rocket.body_sections(0))
    event_depth = length + GROUND_EVENT_DEPTH
    frame = solver_options.frame
    rolling = frame == "non_rolling"
    fixed = solver_options.fixed_step
    controller = solver_options.make_controller(norm=_max_member_rms)

    def members(fn):
        return jax.vmap(fn)(varying) if varying is not None else fn(None)[None]

    y = members(lambda v: initial_state(member_mission(shared, v)))
    y = jnp.broadcast_to(y, (size, 13))
    ok = jnp.asarray(True)
    landed = jnp.asarray(False)
    records = []
    for index, spec in enumerate(phase_specs):

        def times(v, index=index):
            phase = _member_phase(member_mission(shared, v), index)
            return jnp.stack([phase.t0, phase.t1])

        t0, t1 = jnp.broadcast_to(members(times), (size, 2)).T
        flying = ok & ~landed
        tau1 = jnp.where(flying, 1.0, 0.0)
        subs = [diffrax.SubSaveAt(t1=True)]
        count, fields = samples(spec) if samples is not None else (0, ())
        if count:
            # τ1 * [0..1] stays monotonic when τ1 = 0 (a skipped phase)
            grid = tau1 * jnp.linspace(0.0, 1.0, count)
            subs.append(diffrax.SubSaveAt(ts=grid, fn=_sampler(index, tuple(fields), frame)))
        if ts is not None:
            span = jnp.where(t1[0] > t0[0], t1[0] - t0[0], 1.0)
            history_at = jnp.clip((ts - t0[0]) / span, 0.0, tau1)
            if rolling:
                subs.append(diffrax.SubSaveAt(ts=history_at, fn=_body_states))
            else:
                subs.append(diffrax.SubSaveAt(ts=history_at))
        dt0 = None if fixed is None else fixed / jnp.max(jnp.where(t1 > t0, t1 - t0, fixed))
        with tracing():
            solution = diffrax.diffeqsolve(
                diffrax.ODETerm(_block_field(index, frame)),
                solver_options.make_solver(spec.motor_state),
                0.0,
                tau1,
                dt0,
                non_rolling_state(y) if rolling else y,
                args=(shared, varying),
                saveat=diffrax.SaveAt(subs=subs),
                stepsize_controller=controller,
                max_steps=solver_options.max_steps,
                adjoint=solver_options.make_adjoint(),
                event=_ground_event(event_depth) if ground else None,
                throw=False,
            )
        event = solution.result == diffrax.RESULTS.event_occurred
        success = ok & ((solution.result == diffrax.RESULTS.successful) | event)
        result = jnp.where(ok, solution.result._value, -1)
        ok = success
        landed = landed | (event & flying)
        y_end = solution.ys[0][-1]
        y = jnp.where(ok, _body_states(None, y_end, None) if rolling else y_end, jnp.nan)
        tau_end = jnp.where(flying, solution.ts[0][-1], 0.0)
        t_end = t0 + tau_end * (t1 - t0)
        position = 1
        phase_samples = history = end_samples = None
        if count:
            end_samples = _sampler(index, tuple(fields))(tau_end, y, (shared, varying))
            raw = solution.ys[position]
            # times after a ground event are not flown: they hold the end values
            phase_samples = jnp.where(jnp.isfinite(raw), raw, end_samples[None])
            phase_samples = jnp.where(ok, phase_samples, jnp.nan)
            position += 1
        if ts is not None:
            raw = solution.ys[position]
            history = jnp.where(ok & jnp.isfinite(raw), raw, jnp.nan)
        records.append(
            PhaseRecord(
                t0=t0,
                t1=t1,
                t_end=t_end,
                end_samples=end_samples,
                landed=landed,
                end_state=y,
                samples=phase_samples,
                history=history,
                result=result,
                success=success,
                steps=solution.stats["num_steps"],
            )
        )
    return phase_specs, records
