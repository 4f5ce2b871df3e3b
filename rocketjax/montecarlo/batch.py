"""One batched call: Monte Carlo draws x design-grid cells, for any mission.

**Input.** A nominal ``Mission``, the draws (``Assignments``: values with a leading draw axis for
any mission leaves, e.g. from ``Uncertainty.assign``) and optionally the cells of a design grid
(``Assignments`` with a leading cell axis, e.g. ``cant_grid``). Every cell flies the same draws
(common random numbers).

**The unit of work is a block**: one cell and up to ``block_size`` draws, integrated together by
``phases.integrate_block`` as one ODE with one shared adaptive step size (the error norm is the
worst member's RMS scaled error, so every member meets the tolerance). Draws of one cell have
similar spin and so similar step needs; sharing the step controller is cheaper than ``vmap`` of
per-member solves, which pays for the slowest member anyway (``benchmarks/RESULTS.md``).

Blocks are spread over all local devices with ``jax.shard_map`` on a 1-D mesh (on a CPU, one
device per core: ``jax_num_cpu_devices``; the CLI sets it) and run one after another on each
device with ``lax.map``. Work larger than ``max_blocks_per_call`` is split into chunks, with a
progress bar; given a results store (``rocketjax.io.store``), each chunk is saved as it
completes. A block's computation never depends on the device count or chunking, so results
are identical however the work is split.

**Failures are per draw.** The members of a block share one solve, so one member whose
trajectory cannot be integrated (its derivatives turn non-finite, or it needs more than
``max_steps`` steps) fails the whole block. A block whose solve fails is therefore solved again
one draw at a time (blocks of one, with one more compiled solver, cached like the first), so
only the draws that fail on their own are lost; a refined draw's values are exactly those of a
run with ``block_size=1``. This happens only when a block fails: the run without failures does
no extra work. Re-solving singly rather than by bisection is the cheaper of the two: a failing
member runs to ``max_steps`` at the width of the block it is in, which bisection pays once per
level (``log2(block_size)`` levels) and single draws pay once, at width one
(``benchmarks/RESULTS.md``). ``BatchOptions.refine_failures=False`` keeps the block's failure for
all its members.

Every failed draw carries a reason (``BatchResults.reason``, codes into ``FAILURE_REASONS``):
``max_steps`` (a phase reached ``SolverOptions.max_steps``), ``non_finite`` (the draw's initial
state or derivative is non-finite, or its solve succeeded with non-finite outputs),
``impact_before_output`` (the flight reached the ground before a requested output's time, e.g.
the release: that output has no value, the others keep theirs) and ``solver_error`` (any other
diffrax result, e.g. ``dt_min_reached`` or an implicit solver's divergence). A derivative that
turns non-finite in mid-flight makes the step-size controller shrink the step until
``max_steps``, so it is reported as ``max_steps``.

**Output**: ``BatchResults`` with, per requested output (``montecarlo.outputs``), arrays with
leading axes (cells, draws), plus ``success`` (the draw's solve succeeded and its outputs are
sound), ``reason`` and the step count of the block the draw was solved in. No time histories
are kept.
"""

import dataclasses
import math
import os

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from .._validate import MAX_TURN_ANGLE, check_range
from ..dynamics import initial_state, vector_field
from ..flight import SolverOptions
from ..geometry import MAX_CANT
from ..motor import MAX_MISALIGNMENT
from ..phases import SAMPLE_FIELDS, integrate_block, member_mission
from .outputs import MaxSpin, Release
from .uncertainty import Assignments, misalignment_paths, split

DEFAULT_OUTPUTS = (Release(), MaxSpin())

#: Why a draw failed: ``BatchResults.reason`` is 0 for a draw that did not fail and ``i + 1`` for
#: ``FAILURE_REASONS[i]`` (see the module docstring).
FAILURE_REASONS = ("max_steps", "non_finite", "impact_before_output", "solver_error")
MAX_STEPS, NON_FINITE, IMPACT_BEFORE_OUTPUT, SOLVER_ERROR = range(1, 5)
_MAX_STEPS_RESULT = int(diffrax.RESULTS.max_steps_reached._value)


class BatchOptions(eqx.Module):
    """Settings of the batched solve (all static).

    ``burn_samples`` / ``coast_samples``: evenly spaced sample times per burn / coast phase
    (both ends included) for the outputs that take extremes over the flight (max spin, apogee,
    max q, max angle of attack); a phase is sampled only if a requested output needs it."""

    # Tsit5 burns, Bosh3 coasts (their steps are held by stability, where Bosh3 is cheaper per
    # second of flight), a PI controller, rtol = atol = 3e-5: on the paper grid every release
    # point within 0.70 m and every ellipse area within 0.003 % of a Dopri8 1e-10 reference, in
    # 17 % less time than Tsit5 throughout. Looser tolerances are faster on the paper grid
    # (1e-4: 1.40 m) but not on a small rocket (examples/single_stage.toml: 7.8 m of ~610 m at
    # 1e-4, 1.8 m at this default; benchmarks/RESULTS.md).
    solver: SolverOptions = SolverOptions(
        rtol=3e-5, atol=3e-5, max_steps=50_000, pcoeff=0.4, icoeff=0.3, coast_solver="bosh3"
    )
    block_size: int = eqx.field(static=True, default=100)
    burn_samples: int = eqx.field(static=True, default=141)
    coast_samples: int = eqx.field(static=True, default=401)
    max_blocks_per_call: int = eqx.field(static=True, default=64)
    use_all_devices: bool = eqx.field(static=True, default=True)
    progress: bool = eqx.field(static=True, default=True)
    #: solve the draws of a failed block again one at a time (see the module docstring)
    refine_failures: bool = eqx.field(static=True, default=True)

    def __check_init__(self):
        if self.block_size < 1:
            raise ValueError(f"BatchOptions.block_size = {self.block_size}; allowed: >= 1")
        for name in ("burn_samples", "coast_samples"):
            value = getattr(self, name)
            if value < 2:
                raise ValueError(f"BatchOptions.{name} = {value}; allowed: >= 2")
        if self.max_blocks_per_call < 1:
            raise ValueError(
                f"BatchOptions.max_blocks_per_call = {self.max_blocks_per_call}; allowed: >= 1"
            )


class BatchResults(eqx.Module):
    """Per-trajectory results; leading axes (cells, draws).

    ``values[output name][value name]``, e.g. ``values["release"]["position_m"]`` (C, N, 3);
    ``success`` (C, N): the draw's solve succeeded and its outputs are sound (a draw that reached
    the ground before the release is a success whose release values are NaN); ``reason`` (C, N)
    int: 0, or the code of the draw's failure (``FAILURE_REASONS[reason - 1]``; impacts before an
    output included); ``block_steps`` (C, N): steps of the block the trajectory was solved in
    (all phases)."""

    values: dict
    success: jax.Array
    block_steps: jax.Array
    reason: jax.Array

    @property
    def failed(self):
        """(C, N) bool: the draw is missing from at least one requested output."""
        return self.reason != 0

    def failure_counts(self, cell=None) -> dict:
        """``{reason name: count}`` over every reason of ``FAILURE_REASONS`` (zeros included),
        for one cell or (``cell=None``) the whole run."""
        reason = np.asarray(self.reason if cell is None else self.reason[cell])
        return {name: int(np.sum(reason == i + 1)) for i, name in enumerate(FAILURE_REASONS)}

    @property
    def release_position(self):
        return self.values["release"]["position_m"]

    @property
    def release_altitude(self):
        return -self.values["release"]["position_m"][..., 2]

    @property
    def max_spin(self):
        return self.values["max_spin"]["rad_s"]


def _sample_plan(outputs, options: BatchOptions):
    def plan(spec):
        fields = {f for output in outputs for f in output.fields(spec)}
        if not fields:
            return 0, ()
        count = options.burn_samples if spec.motor_state == "burning" else options.coast_samples
        return count, tuple(f for f in SAMPLE_FIELDS if f in fields)

    return plan


def solve_block(shared, cell, draws, size: int, options: BatchOptions, outputs):
    """One block: ``shared`` mission (assigned leaves ``None``), ``cell`` (this cell's leaves,
    no batch axis, or ``None``), ``draws`` (the members' leaves with a leading axis of
    ``size``). Returns ``(values, success (size,), steps ())``."""
    values, success, steps, _, _ = _solve_block(shared, cell, draws, size, options, outputs)
    return values, success, steps


def _start_is_finite(base, draws, size):
    """(size,) True where a member's initial state and its derivative there are finite."""

    def member(v):
        mission = member_mission(base, v)
        phase = mission.phases()[0]
        y0 = initial_state(mission)
        dy = vector_field(phase.t0, y0, (mission, phase))
        return jnp.all(jnp.isfinite(y0)) & jnp.all(jnp.isfinite(dy))

    finite = jax.vmap(member)(draws) if draws is not None else member(None)[None]
    return jnp.broadcast_to(finite, (size,))


def _solve_block(shared, cell, draws, size: int, options: BatchOptions, outputs):
    """:func:`solve_block` plus the members' failure codes (size,) and whether the block's solve
    succeeded (a scalar)."""
    base = shared if cell is None else eqx.combine(cell, shared)
    plan = _sample_plan(outputs, options)
    specs, records = integrate_block(base, draws, size, options.solver, samples=plan)
    samples = []
    for spec, record in zip(specs, records, strict=True):
        _, fields = plan(spec)
        if record.samples is None:
            samples.append(None)
        else:
            samples.append({f: record.samples[..., i] for i, f in enumerate(fields)})
    values = {o.name: o.evaluate(specs, records, samples, base, draws) for o in outputs}
    ok = records[-1].success
    sound = jnp.full((size,), True)
    missed = jnp.full((size,), False)
    for output in outputs:
        sound = sound & output.valid(values[output.name])
        missed = missed | output.missed(values[output.name])
    steps = sum(r.steps for r in records)
    # the diffrax result of the first phase that failed (records[i].result is -1 after it)
    first = jnp.asarray(0)
    for record in records:
        first = jnp.where((first == 0) & ~record.success, record.result, first)
    block_reason = jnp.where(first == _MAX_STEPS_RESULT, MAX_STEPS, SOLVER_ERROR)
    finite_start = _start_is_finite(base, draws, size)
    reason = jnp.where(
        ok,
        jnp.where(~sound, NON_FINITE, jnp.where(missed, IMPACT_BEFORE_OUTPUT, 0)),
        jnp.where(finite_start, block_reason, NON_FINITE),
    )
    return values, ok & sound, steps, reason.astype(jnp.int32), ok


def _solve_blocks(shared, cells, draws, units, size, options, outputs, reasons=False):
    # ``units`` (U,) gives lax.map its length when nothing varies (cells and draws None)
    def one(args):
        cell, member_draws, _ = args
        if reasons:
            return _solve_block(shared, cell, member_draws, size, options, outputs)
        return solve_block(shared, cell, member_draws, size, options, outputs)

    return jax.lax.map(one, (cells, draws, units))


def _device_mesh(options: BatchOptions):
    # The implicit solver's root finder (optimistix/lineax) fails to trace under shard_map
    # ("pytree does not match out_structure"), so Kvaerno5 runs on one device.
    implicit = "kvaerno5" in (options.solver.solver, options.solver.coast_solver)
    single = implicit or not options.use_all_devices
    devices = jax.local_devices()[:1] if single else jax.local_devices()
    return Mesh(np.asarray(devices), ("blocks",))


def make_block_solver(options: BatchOptions, outputs, size: int, reasons: bool = False):
    """A jitted ``(shared, cells (U, ...), draws (U, size, ...), units (U,)) -> (values, success,
    steps)`` over U blocks, sharded over the local devices (U a multiple of the device count).
    ``reasons=True`` appends the members' failure codes (U, size) and each block's solve
    success (U,).

    Not differentiable in reverse mode (nor is ``shard_map`` here; ``montecarlo.gradients`` is
    the differentiable path), so the solves use diffrax's ``ForwardMode`` adjoint: a plain
    while loop instead of the checkpointed one, the same steps and arithmetic, and a program
    that traces faster (a fresh process's second run of the paper grid: 17.0 s -> 10.4 s
    together with caching every compile; ``benchmarks/RESULTS.md``)."""
    mesh = _device_mesh(options)
    options = dataclasses.replace(
        options, solver=dataclasses.replace(options.solver, forward_mode=True)
    )

    def run(shared, cells, draws, units):
        return _solve_blocks(shared, cells, draws, units, size, options, outputs, reasons)

    if mesh.size == 1:
        return eqx.filter_jit(run)
    blocks = PartitionSpec("blocks")
    sharded = jax.shard_map(
        run,
        mesh=mesh,
        in_specs=(PartitionSpec(), blocks, blocks, blocks),
        out_specs=(blocks,) * (5 if reasons else 3),
        check_vma=False,
    )
    replicated = NamedSharding(mesh, PartitionSpec())
    by_block = NamedSharding(mesh, blocks)
    return jax.jit(sharded, in_shardings=(replicated, by_block, by_block, by_block))


_SOLVER_CACHE = {}


def _cached_solver(options: BatchOptions, outputs, size, reasons=True):
    # the compiled solver depends on neither the block size (its ``size`` argument is), the
    # chunking, the progress bar nor the refinement: options differing only in them share it
    options = dataclasses.replace(
        options, block_size=1, max_blocks_per_call=1, progress=False, refine_failures=True
    )
    key = (options, outputs, size, reasons, tuple(jax.local_devices()))
    if key not in _SOLVER_CACHE:
        _SOLVER_CACHE[key] = make_block_solver(options, outputs, size, reasons)
    return _SOLVER_CACHE[key]


def cant_paths(rocket) -> tuple:
    """Paths of every fin set's cant (elements of ``Stage.fin_cants``, rad), in
    ``Rocket.fin_sets`` order (stage 1 first)."""
    return tuple(
        f"rocket.stages[{k}].fin_cants[{j}]"
        for k, stage in enumerate(rocket.stages)
        for j in range(len(stage.fin_sets))
    )


def cant_grid(mission, cants) -> Assignments:
    """Design-grid cells of fin cants: ``cants`` (C, n_fin_sets), rad."""
    cants = np.atleast_2d(np.asarray(cants, dtype=float))
    n_fin_sets = len(mission.rocket.fin_sets)
    if cants.shape[1] != n_fin_sets:
        raise ValueError(
            f"cant grid has shape {cants.shape}; expected (cells, {n_fin_sets}), one column per "
            "fin set"
        )
    check_range("cant grid", "cants", cants, -MAX_CANT, MAX_CANT, unit="rad")
    return Assignments(cant_paths(mission.rocket), tuple(cants[:, j] for j in range(n_fin_sets)))


def misalignment_draws(mission, phi, theta) -> Assignments:
    """Draws of every stage's thrust misalignment: ``phi``, ``theta`` (N, n_stages), rad."""
    phi, theta = np.asarray(phi, dtype=float), np.asarray(theta, dtype=float)
    n_stages = mission.rocket.num_stages
    for name, value in (("phi", phi), ("theta", theta)):
        if value.ndim != 2 or value.shape[1] != n_stages:
            raise ValueError(
                f"{name} has shape {value.shape}; expected (draws, {n_stages}), one column per "
                "stage"
            )
    paths, values = [], []
    for k in range(n_stages):
        paths.extend(misalignment_paths(k))
        values.extend([phi[:, k], theta[:, k]])
    return Assignments(tuple(paths), tuple(values))


def _check_values(draws: Assignments):
    """Range checks of drawn values that the model's constructors would apply."""
    for path, value in zip(draws.paths, draws.values, strict=True):
        if path.endswith(".thrust_misalignment"):
            check_range(path, "draws", value, -MAX_MISALIGNMENT, MAX_MISALIGNMENT, unit="rad")
        elif path.endswith("_azimuth") or path in ("launch.azimuth", "launch.roll"):
            check_range(path, "draws", value, -MAX_TURN_ANGLE, MAX_TURN_ANGLE, unit="rad")
        elif ".fin_cants" in path:
            check_range(path, "cells", value, -MAX_CANT, MAX_CANT, unit="rad")
        else:
            check_range(path, "draws", value)


#: Estimated host memory per trajectory value (bytes): a float64 held in up to four copies at
#: once (the drawn values and their blocked copy; the gathered chunks and the per-trajectory
#: arrays).
_BYTES_PER_VALUE = 4 * 8
#: Values per trajectory and output, an upper bound (Release and Impact hold 9, plus one per
#: stage for MaxSpin), and the per-trajectory bookkeeping (success, reason, steps).
_VALUES_PER_OUTPUT = 16
_BOOKKEEPING_VALUES = 3


def available_memory() -> int | None:
    """Memory the system can give this process now (bytes; Linux ``MemAvailable``, else the free
    physical pages), or ``None`` where neither is known."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def memory_estimate(
    n_draws: int, n_cells: int, draw_values: int, outputs, n_stages: int, variants: int = 1
) -> int:
    """Estimated host memory (bytes) of a batch of ``n_draws`` draws (``draw_values`` numbers
    each) over ``n_cells`` cells with ``outputs``, the draws repeated ``variants`` times (the
    error budget); the per-block device memory (a few MB per block) is not included."""
    per_trajectory = _VALUES_PER_OUTPUT * len(outputs) + n_stages + _BOOKKEEPING_VALUES
    draws = n_draws * variants
    return _BYTES_PER_VALUE * (draws * draw_values + draws * n_cells * per_trajectory)


def check_memory(
    n_draws: int, n_cells: int, draw_values: int, outputs, n_stages: int, name, variants=1
):
    """Raise ``ValueError`` naming ``name`` (e.g. ``"--draws"``) when :func:`memory_estimate`
    exceeds the available memory, with the largest draw count that fits."""
    args = (n_cells, draw_values, outputs, n_stages, variants)
    need = memory_estimate(n_draws, *args)
    have = available_memory()
    if have is None or need <= have:
        return
    layout = f"{n_cells} cells" + (f" x {variants} error-budget variants" if variants > 1 else "")
    raise ValueError(
        f"{name} {n_draws}: the run needs about {need / 1e9:.3g} GB of memory ({layout}; an "
        f"estimate), more than the {have / 1e9:.3g} GB available; allowed: at most "
        f"{have // memory_estimate(1, *args)} draws"
    )


def block_layout(n_draws: int, block_size: int):
    """(block, blocks per cell, padded index): draws are cut into equal blocks, the last padded
    by repeating the last draw."""
    block = min(block_size, n_draws)
    blocks_per_cell = math.ceil(n_draws / block)
    pad_index = np.minimum(np.arange(blocks_per_cell * block), n_draws - 1)
    return block, blocks_per_cell, pad_index


def _settings(options: BatchOptions) -> str:
    """The options that change results (all but ``progress``), as text."""
    return repr(
        {f.name: getattr(options, f.name) for f in dataclasses.fields(options)}
        | {"progress": None}
    )


def _take(part, index):
    return None if part is None else jax.tree.map(lambda x: np.asarray(x)[index], part)


def run_batch(
    mission,
    draws: Assignments | None = None,
    cells: Assignments | None = None,
    options: BatchOptions | None = None,
    outputs=DEFAULT_OUTPUTS,
    store=None,
) -> BatchResults:
    """Integrate every (cell, draw) pair (see the module docstring).

    **Arguments:**
    - ``draws``: ``Assignments`` with a leading draw axis N (``None``: one nominal flight).
    - ``cells``: ``Assignments`` with a leading cell axis C (``None``: one cell, the nominal).
    - ``outputs``: a tuple of output objects (``montecarlo.outputs``).
    - ``store``: a results store (``rocketjax.io.store.ChunkStore``): each finished chunk is
      saved as it completes, and chunks already in the store are loaded, not recomputed (the
      draw-by-draw solve of a failed block is not stored: a resumed run repeats it).

    **Returns:** ``BatchResults`` with leading axes (C, N).
    """
    options = BatchOptions() if options is None else options
    outputs = tuple(outputs)
    names = [o.name for o in outputs]
    if len(set(names)) != len(names):
        raise ValueError(f"outputs {names} name an output more than once")
    draws = Assignments((), ()) if draws is None else draws
    cells = Assignments((), ()) if cells is None else cells
    draws.check(mission)
    cells.check(mission)
    _check_values(draws)
    _check_values(cells)
    # Work is laid out and gathered on the host (numpy): the sharded call then only scatters its
    # inputs and returns per-device blocks, with no cross-device collective outside shard_map
    # (an all-to-all there can hit XLA's CPU rendezvous timeout when the machine is overloaded).
    host = lambda a: Assignments(a.paths, tuple(np.asarray(v, dtype=float) for v in a.values))
    draws, cells = host(draws), host(cells)
    n_draws = draws.size if draws.paths else 1
    n_cells = cells.size if cells.paths else 1
    block, blocks_per_cell, pad_index = block_layout(n_draws, options.block_size)
    n_units = n_cells * blocks_per_cell
    cell_of_unit = np.repeat(np.arange(n_cells), blocks_per_cell)
    draw_of_unit = np.tile(pad_index.reshape(blocks_per_cell, block), (n_cells, 1))
    shared, (cell_part, draw_part) = split(mission, cells, draws)
    if not cells.paths:
        cell_part = None
    if not draws.paths:
        draw_part = None

    layout = {"block": block, "cells": n_cells, "draws": n_draws}
    solved = _solve_units(
        options,
        outputs,
        block,
        shared,
        cell_part,
        draw_part,
        cell_of_unit,
        draw_of_unit,
        store,
        layout,
    )
    values, success, steps, reason, block_ok = solved
    reason_units = reason
    padded = blocks_per_cell * block

    def per_trajectory(x):
        x = np.asarray(x).reshape((n_cells, padded) + x.shape[2:])
        return x[:, :n_draws]

    steps = np.broadcast_to(np.asarray(steps)[:, None], (n_units, block))
    values, success, steps, reason = jax.tree.map(per_trajectory, (values, success, steps, reason))
    failed_units = np.flatnonzero(~np.asarray(block_ok, dtype=bool))
    if options.refine_failures and block > 1 and failed_units.size:
        # the draws of every failed block, once each (the last block's padding left out)
        cells_, draws_ = [], []
        for unit in failed_units:
            # a member whose start is non-finite fails alone too: not solved again
            start_bad = np.asarray(reason_units[unit]) == NON_FINITE
            members = np.unique(draw_of_unit[unit][~start_bad])
            cells_.append(np.full(members.size, cell_of_unit[unit]))
            draws_.append(members)
        cell_index, draw_index = np.concatenate(cells_), np.concatenate(draws_)
        single = _solve_units(
            options, outputs, 1, shared, cell_part, draw_part, cell_index, draw_index[:, None]
        )
        s_values, s_success, s_steps, s_reason, _ = single
        where = (cell_index, draw_index)

        def scatter(whole, part):
            whole = np.array(whole)
            whole[where] = np.asarray(part)[:, 0]
            return whole

        values = jax.tree.map(scatter, values, s_values)
        success = scatter(success, s_success)
        reason = scatter(reason, s_reason)
        steps = scatter(steps, np.asarray(s_steps)[:, None])
    values = jax.tree.map(jnp.asarray, values)
    values = {o.name: o.finish(mission, values[o.name]) for o in outputs}
    return BatchResults(
        values=values,
        success=jnp.asarray(success),
        block_steps=jnp.asarray(steps),
        reason=jnp.asarray(reason),
    )


def _solve_units(
    options,
    outputs,
    size,
    shared,
    cell_part,
    draw_part,
    cell_of_unit,
    draw_of_unit,
    store=None,
    layout=None,
):
    """Solve the blocks ``unit = 0 .. U-1`` of ``size`` members (cell ``cell_of_unit[unit]``,
    draws ``draw_of_unit[unit]`` (U, size)) in chunks of up to ``max_blocks_per_call``; returns
    the gathered ``(values, success, steps, reason, block success)`` with leading axis U. With a
    ``store`` (and ``layout``: the run's sizes for it), finished chunks are saved as they complete
    and chunks already in the store are loaded."""
    n_units = len(cell_of_unit)
    solver = _cached_solver(options, outputs, size)
    n_devices = _device_mesh(options).size
    per_call = min(options.max_blocks_per_call, n_units)
    per_call = math.ceil(per_call / n_devices) * n_devices
    n_calls = math.ceil(n_units / per_call)
    results = []
    if store is not None:
        from ..io.store import fingerprint

        names = [o.name for o in outputs]
        store.begin(
            {"units": n_units, "per_call": per_call, "calls": n_calls, **layout},
            fingerprint(shared, cell_part, draw_part, _settings(options), names),
        )
    from ..progress import bar

    label = "trajectory chunks" if size > 1 else "failed blocks, draw by draw"
    for i in bar(
        range(n_calls), desc=label, unit="chunk", enabled=(options.progress and n_calls > 1)
    ):
        result = None if store is None else store.load(i)
        if result is None:
            units = np.minimum(np.arange(i * per_call, (i + 1) * per_call), n_units - 1)
            unit_cells = _take(cell_part, cell_of_unit[units])
            unit_draws = _take(draw_part, draw_of_unit[units])
            result = jax.device_get(solver(shared, unit_cells, unit_draws, units))
            if store is not None:
                store.save(i, result)
        results.append(result)
    return jax.tree.map(lambda *xs: np.concatenate(xs)[:n_units], *results)
