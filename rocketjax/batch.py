"""One batched call: Monte Carlo misalignment draws x fin-cant cells.

The unit of work is a *block*: one cant cell and ``block_size`` misalignment draws, integrated
together as one ODE of state (block_size, 13) with one shared adaptive step size — the error norm
is the maximum over members of each member's RMS scaled error, so every member meets the
tolerance. Draws in one cell have similar spin and so similar step needs; sharing the step
controller is ~2x cheaper than ``vmap`` of per-member solves, which pays for the slowest member
anyway (see ``benchmarks/RESULTS.md``).

Blocks are spread over all local devices with ``jax.shard_map`` on a 1-D mesh (on a CPU, start
Python with ``XLA_FLAGS=--xla_force_host_platform_device_count=<cores>``; the CLI does this) and
run one after another on each device with ``lax.map``. Work larger than ``max_blocks_per_call``
is split into chunks, with a progress bar. A block's computation never depends on the device
count or chunking, so results are identical however the work is split.

Outputs per trajectory: release point (centre of mass at the release time, ground frame),
maximum |omega_x| during each stage's burn (sampled at ``spin_samples`` points per burn), and
success (the block's solve succeeded and the outputs are finite). No time histories are kept.
"""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from jaxtyping import Array, Bool, Float

from ._validate import check_range
from .dynamics import initial_state, outputs, vector_field
from .flight import SolverOptions
from .geometry import MAX_CANT
from .mission import Mission
from .motor import MAX_MISALIGNMENT


class BatchOptions(eqx.Module):
    """Settings of the batched solve (all static)."""

    # Tsit5 at rtol = atol = 3e-5: the cheapest setting that keeps every release point of the
    # paper grid within 10 m and each ellipse area within 0.1 % of a tight reference
    # (benchmarks/RESULTS.md).
    solver: SolverOptions = SolverOptions(rtol=3e-5, atol=3e-5, max_steps=50_000)
    block_size: int = eqx.field(static=True, default=100)
    spin_samples: int = eqx.field(static=True, default=141)
    max_blocks_per_call: int = eqx.field(static=True, default=64)
    use_all_devices: bool = eqx.field(static=True, default=True)
    progress: bool = eqx.field(static=True, default=True)

    def __check_init__(self):
        if self.block_size < 1:
            raise ValueError(f"BatchOptions.block_size = {self.block_size}; must be >= 1")
        if self.spin_samples < 2 and self.spin_samples != 0:
            raise ValueError(
                f"BatchOptions.spin_samples = {self.spin_samples}; must be >= 2, or 0 for no spin "
                "samples (max_spin is then NaN; cheaper reverse-mode gradients of the release "
                "points)"
            )
        if self.max_blocks_per_call < 1:
            raise ValueError("BatchOptions.max_blocks_per_call must be >= 1")


class TrajectoryOutputs(eqx.Module):
    """Per-trajectory outputs; leading axes are the batch axes."""

    release_position: Float[Array, "... 3"]  # m, ground frame, centre of mass at release
    max_spin: Float[Array, "... s"]  # rad/s, max |omega_x| during each stage's burn
    success: Bool[Array, "..."]
    block_steps: Float[Array, "..."]  # accepted steps of the block the trajectory was in

    @property
    def release_altitude(self):
        return -self.release_position[..., 2]


def _with_misalignment(mission: Mission, phi, theta) -> Mission:
    rocket = mission.rocket
    for k in range(rocket.num_stages):
        rocket = rocket.with_misalignment(k, phi[k], theta[k])
    return eqx.tree_at(lambda m: m.rocket, mission, rocket)


def _with_cant(mission: Mission, cant) -> Mission:
    return eqx.tree_at(lambda m: m.rocket, mission, mission.rocket.with_cant(cant))


def _block_field(t, y, args):
    mission, phase, phi, theta = args
    return jax.vmap(
        lambda yi, p, th: vector_field(t, yi, (_with_misalignment(mission, p, th), phase))
    )(y, phi, theta)


def _max_member_rms(y):
    return jnp.max(jnp.sqrt(jnp.mean(jnp.square(y), axis=-1)))


def solve_block(mission: Mission, cant, phi, theta, options: BatchOptions):
    """One cell's block: ``cant`` (n_fin_sets,), ``phi``/``theta`` (B, n_stages) in rad.

    Returns (release_position (B, 3), max_spin (B, n_stages), success (B,), steps ())."""
    mission = _with_cant(mission, cant)
    solver_options = options.solver
    solver = solver_options.make_solver()
    if solver_options.fixed_step is None:
        controller = diffrax.PIDController(
            rtol=solver_options.rtol, atol=solver_options.atol, norm=_max_member_rms
        )
    else:
        controller = diffrax.ConstantStepSize()
    y = jnp.broadcast_to(initial_state(mission), (phi.shape[0], 13))
    ok = jnp.asarray(True)
    steps = jnp.asarray(0)
    spins = []
    phases = mission.phases()
    for phase in phases:
        t1 = jnp.where(ok, phase.t1, phase.t0)
        subs = [diffrax.SubSaveAt(t1=True)]
        if phase.motor_state == "burning" and options.spin_samples:
            # t0 + span * [0..1] stays monotonic even when span = 0 (a skipped phase)
            grid = phase.t0 + (t1 - phase.t0) * jnp.linspace(0.0, 1.0, options.spin_samples)
            subs.append(diffrax.SubSaveAt(ts=grid, fn=lambda t, y, args: y[:, 10]))
        solution = diffrax.diffeqsolve(
            diffrax.ODETerm(_block_field),
            solver,
            phase.t0,
            t1,
            solver_options.fixed_step,
            y,
            args=(mission, phase, phi, theta),
            saveat=diffrax.SaveAt(subs=subs),
            stepsize_controller=controller,
            max_steps=solver_options.max_steps,
            adjoint=solver_options.make_adjoint(),
            throw=False,
        )
        ok = ok & (solution.result == diffrax.RESULTS.successful)
        steps = steps + solution.stats["num_steps"]
        y = jnp.where(ok, solution.ys[0][-1], jnp.nan)
        if phase.motor_state == "burning":
            if options.spin_samples:
                spins.append(jnp.max(jnp.abs(solution.ys[1]), axis=0))
            else:
                spins.append(jnp.full(y.shape[0], jnp.nan))
    last = phases[-1]
    release = jax.vmap(lambda yi: outputs(last.t1, yi, mission, last)["position_G"])(y)
    max_spin = jnp.stack(spins, axis=-1)
    success = ok & jnp.all(jnp.isfinite(release), axis=-1)
    if options.spin_samples:
        success = success & jnp.all(jnp.isfinite(max_spin), axis=-1)
    return release, max_spin, success, steps


def _solve_blocks(mission, cants, phis, thetas, options):
    def one(args):
        return solve_block(mission, *args, options)

    return jax.lax.map(one, (cants, phis, thetas))


def _device_mesh(options: BatchOptions):
    # The implicit solver's root finder (optimistix/lineax) fails to trace under shard_map
    # ("pytree does not match out_structure"), so Kvaerno5 runs on one device.
    implicit = options.solver.solver == "kvaerno5"
    single = implicit or not options.use_all_devices
    devices = jax.local_devices()[:1] if single else jax.local_devices()
    return Mesh(np.asarray(devices), ("blocks",))


def make_block_solver(options: BatchOptions):
    """A jitted ``(mission, cants (U, F), phis (U, B, S), thetas (U, B, S)) -> outputs`` over
    blocks, sharded over the local devices (U must be a multiple of the device count)."""
    mesh = _device_mesh(options)
    if mesh.size == 1:
        return jax.jit(lambda m, c, p, t: _solve_blocks(m, c, p, t, options))
    blocks = PartitionSpec("blocks")
    sharded = jax.shard_map(
        lambda m, c, p, t: _solve_blocks(m, c, p, t, options),
        mesh=mesh,
        in_specs=(PartitionSpec(), blocks, blocks, blocks),
        out_specs=(blocks, blocks, blocks, blocks),
        check_vma=False,
    )
    replicated = NamedSharding(mesh, PartitionSpec())
    by_block = NamedSharding(mesh, blocks)
    return jax.jit(sharded, in_shardings=(replicated, by_block, by_block, by_block))


_SOLVER_CACHE = {}


def _cached_solver(options: BatchOptions):
    key = (options, tuple(jax.local_devices()))
    if key not in _SOLVER_CACHE:
        _SOLVER_CACHE[key] = make_block_solver(options)
    return _SOLVER_CACHE[key]


def _check_batch_inputs(mission: Mission, cants, phi, theta):
    rocket = mission.rocket
    n_fin_sets = len(rocket.fin_sets)
    if cants.ndim != 2 or cants.shape[1] != n_fin_sets:
        raise ValueError(
            f"run_batch: cants has shape {cants.shape}; expected (cells, {n_fin_sets}), one "
            "column per fin set"
        )
    for name, value in (("phi", phi), ("theta", theta)):
        if value.ndim != 2 or value.shape[1] != rocket.num_stages:
            raise ValueError(
                f"run_batch: {name} has shape {value.shape}; expected (draws, "
                f"{rocket.num_stages}), one column per stage"
            )
    check_range("run_batch", "cants", cants, -MAX_CANT, MAX_CANT, unit="rad")
    check_range("run_batch", "phi", phi, -MAX_MISALIGNMENT, MAX_MISALIGNMENT, unit="rad")
    check_range("run_batch", "theta", theta, unit="rad")


def run_batch(mission: Mission, cants, phi, theta, options: BatchOptions | None = None):
    """Integrate every (cant cell, draw) pair.

    **Arguments:**
    - ``cants``: (C, n_fin_sets) cant angles, rad.
    - ``phi``, ``theta``: (N, n_stages) misalignment angles and azimuths, rad (the same draws for
      every cell: common random numbers).

    **Returns:** ``TrajectoryOutputs`` with leading axes (C, N).
    """
    options = BatchOptions() if options is None else options
    # Work is laid out and gathered on the host (numpy): the sharded call then only scatters its
    # inputs and returns per-device blocks, with no cross-device collective outside shard_map
    # (an all-to-all there can hit XLA's CPU rendezvous timeout when the machine is overloaded).
    cants = np.atleast_2d(np.asarray(cants, dtype=float))
    phi, theta = np.asarray(phi, dtype=float), np.asarray(theta, dtype=float)
    _check_batch_inputs(mission, cants, phi, theta)
    n_cells, n_draws = cants.shape[0], phi.shape[0]
    block = min(options.block_size, n_draws)
    blocks_per_cell = math.ceil(n_draws / block)
    padded = blocks_per_cell * block
    pad_index = np.minimum(np.arange(padded), n_draws - 1)  # repeat the last draw as padding
    phi_blocks = phi[pad_index].reshape(blocks_per_cell, block, -1)
    theta_blocks = theta[pad_index].reshape(blocks_per_cell, block, -1)
    unit_cants = np.repeat(cants, blocks_per_cell, axis=0)
    unit_phi = np.tile(phi_blocks, (n_cells, 1, 1))
    unit_theta = np.tile(theta_blocks, (n_cells, 1, 1))
    n_units = unit_cants.shape[0]

    solver = _cached_solver(options)
    n_devices = _device_mesh(options).size
    per_call = min(options.max_blocks_per_call, n_units)
    per_call = math.ceil(per_call / n_devices) * n_devices
    n_calls = math.ceil(n_units / per_call)
    results = []
    chunks = range(n_calls)
    if options.progress and n_calls > 1:
        from tqdm.auto import tqdm

        chunks = tqdm(chunks, desc="trajectory chunks", unit="chunk")
    for i in chunks:
        index = np.minimum(np.arange(i * per_call, (i + 1) * per_call), n_units - 1)
        out = solver(mission, unit_cants[index], unit_phi[index], unit_theta[index])
        results.append(jax.device_get(out))
    release, spin, success, steps = (
        np.concatenate([r[j] for r in results])[:n_units] for j in range(4)
    )

    def per_trajectory(x):
        x = x.reshape((n_cells, padded) + x.shape[2:])
        return jnp.asarray(x[:, :n_draws])

    steps_per_trajectory = np.broadcast_to(steps[:, None], (n_units, block))
    return TrajectoryOutputs(
        release_position=per_trajectory(release),
        max_spin=per_trajectory(spin),
        success=per_trajectory(success),
        block_steps=per_trajectory(steps_per_trajectory),
    )
