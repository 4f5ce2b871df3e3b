"""Anatomy of the reverse-mode cost: one right-hand side and one Tsit5 step, forward and VJP.

The block of 100 draws at (δ1, δ2) = (0.5°, 0.1°) is integrated to 2.52 s into the first burn
(τ = 0.9 of the burn in the phase loop's normalised time),
then each variant runs 200 times inside one ``lax.scan`` (time advanced every iteration, so no
time-dependent term is hoisted out of the loop) and the median per-iteration time of 5 runs is
printed, in µs:

* ``rhs_forward``: the block right-hand side (``phases._block_field``);
* ``rhs_vjp``: its value and VJP (``jax.vjp``, one cotangent);
* ``rhs_jvp2``: its value and two tangents (``jax.vmap`` of ``jax.jvp``), what forward-mode
  sensitivities of (δ1, δ2) cost;
* ``step_forward``: one diffrax Tsit5 step (its first stage recomputed, then six new
  stages: seven right-hand sides);
* ``step_vjp_diffrax``: value and VJP of that step, stages in diffrax's checkpointed stage loop;
* ``step_vjp_unrolled``: the same Tsit5 step written straight-line (Python loop over stages);
* ``step_vjp_reverse_stage_loop``: a ``jax.custom_vjp`` whose backward walks the stages in
  reverse in a ``fori_loop``, recomputing one stage VJP at a time from the stored stage inputs.

    python benchmarks/bench_step_vjp.py            # both on all cores and pinned to one core
    python benchmarks/bench_step_vjp.py run        # this process only

The pinned run uses ``taskset -c 0`` (Linux): it shows how much of the derivative cost is XLA's
CPU runtime spreading independent kernels over threads.
"""

import json
import shutil
import subprocess
import sys
import time

REPEATS = 200


def run():
    import diffrax
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import rocketjax as rj  # noqa: F401  (enables float64)
    from rocketjax.dynamics import initial_state
    from rocketjax.montecarlo.uncertainty import default_misalignment, split
    from rocketjax.phases import _block_field as phase_field
    from rocketjax.phases import member_mission
    from rocketjax.studies.paper import rocket as paper

    mission = paper.paper_mission()
    mission = eqx.tree_at(
        lambda m: m.rocket, mission, mission.rocket.with_cant(jnp.radians(jnp.array([0.5, 0.1])))
    )
    uncertainty = default_misalignment(2)
    draws = uncertainty.assign(mission, uncertainty.sample(jax.random.key(0), 100, mission))
    shared, (varying,) = split(mission, draws)
    args = (shared, varying)
    _block_field = phase_field(0)  # the burn-1 block field, in normalised phase time τ
    y0 = jax.vmap(lambda v: initial_state(member_mission(shared, v)))(varying)
    t_start = 0.9  # τ: 2.52 s into the 2.8 s burn
    state = diffrax.diffeqsolve(
        diffrax.ODETerm(_block_field),
        diffrax.Tsit5(),
        0.0,
        t_start,
        None,
        y0,
        args=args,
        stepsize_controller=diffrax.PIDController(rtol=3e-5, atol=3e-5),
    ).ys[-1]
    cotangent = jnp.ones_like(state)
    dt = 0.01 / 2.8  # 0.01 s in τ

    def field(t, y):
        return _block_field(t, y, args)

    tableau = diffrax.Tsit5.tableau
    a = np.zeros((7, 7))
    for i, row in enumerate(tableau.a_lower):
        a[i + 1, : len(row)] = row
    c = np.concatenate([[0.0], tableau.c])
    b_sol, b_err = np.asarray(tableau.b_sol), np.asarray(tableau.b_error)

    def stages(t, y0, k0):
        ks, zs = [k0], [y0]
        for i in range(1, 7):
            z = y0 + dt * sum(float(a[i, j]) * ks[j] for j in range(i))
            zs.append(z)
            ks.append(field(t + c[i] * dt, z))
        return jnp.stack(zs), jnp.stack(ks)

    def combine(y0, ks):
        return y0 + dt * jnp.tensordot(b_sol, ks, 1), dt * jnp.tensordot(b_err, ks, 1), ks[6]

    def unrolled_step(t, y0, k0):
        return combine(y0, stages(t, y0, k0)[1])

    @jax.custom_vjp
    def reverse_loop_step(t, y0, k0):
        return unrolled_step(t, y0, k0)

    def reverse_loop_fwd(t, y0, k0):
        zs, ks = stages(t, y0, k0)
        return combine(y0, ks), (t, zs)

    def reverse_loop_bwd(residuals, cotangents):
        t, zs = residuals
        y1_bar, err_bar, k_last_bar = cotangents
        k_bar = dt * (b_sol[:, None, None] * y1_bar + b_err[:, None, None] * err_bar)
        k_bar = k_bar.at[6].add(k_last_bar)
        a_j, c_j = jnp.asarray(a), jnp.asarray(c)

        def body(n, carry):
            i = 6 - n
            k_bar, y0_bar = carry
            _, vjp = jax.vjp(lambda z: field(t + c_j[i] * dt, z), zs[i])
            (z_bar,) = vjp(k_bar[i])
            return k_bar + dt * a_j[i][:, None, None] * z_bar, y0_bar + z_bar

        k_bar, y0_bar = jax.lax.fori_loop(0, 6, body, (k_bar, y1_bar))
        return jnp.zeros_like(t), y0_bar, k_bar[0]

    reverse_loop_step.defvjp(reverse_loop_fwd, reverse_loop_bwd)

    solver = diffrax.Tsit5()
    term = diffrax.ODETerm(_block_field)

    def diffrax_step(t, y0, k0):
        y1, err, dense, solver_state, _ = solver.step(
            term, t, t + dt, y0, args, (False, k0), made_jump=False
        )
        return y1, err, solver_state[1]

    def timed_loop(body):
        def loop(y, v):
            def one(carry, _):
                t, y, v = carry
                y, v = body(t, y, v)
                return (t + 1e-6, y, v), None

            return jax.lax.scan(one, (jnp.asarray(t_start), y, v), None, length=REPEATS)[0]

        return jax.jit(loop)

    def rhs_forward(t, y, v):
        return y + 1e-9 * field(t, y), v

    def rhs_vjp(t, y, v):
        value, vjp = jax.vjp(lambda z: field(t, z), y)
        return y + 1e-9 * value, v + 1e-9 * vjp(v)[0]

    def rhs_jvp2(t, y, v):
        tangents = jnp.stack([v, 2.0 * v])

        def jvp(w):
            return jax.jvp(lambda z: field(t, z), (y,), (w,))

        value, out = jax.vmap(jvp, out_axes=(None, 0))(tangents)
        return y + 1e-9 * value, v + 1e-9 * jnp.sum(out, axis=0)

    def step_forward(t, y, v):
        return y + 1e-9 * diffrax_step(t, y, field(t, y))[0], v

    def step_vjp(step):
        def body(t, y, v):
            k0 = field(t, y)
            out, vjp = jax.vjp(lambda z, k: step(t, z, k), y, k0)
            y_bar, _ = vjp((v, v, v))
            return y + 1e-9 * out[0], v + 1e-9 * y_bar

        return body

    # the three step variants compute the same derivative
    k0 = field(jnp.asarray(t_start), state)
    reference = jax.vjp(lambda z, k: diffrax_step(t_start, z, k), state, k0)[1]
    cts = (cotangent, 0.3 * cotangent, 0.1 * cotangent)
    for step in (unrolled_step, reverse_loop_step):
        other = jax.vjp(lambda z, k, step=step: step(jnp.asarray(t_start), z, k), state, k0)[1]
        for x, y in zip(reference(cts), other(cts), strict=True):
            assert float(jnp.max(jnp.abs(x - y)) / jnp.max(jnp.abs(x))) < 1e-10

    variants = {
        "rhs_forward": rhs_forward,
        "rhs_vjp": rhs_vjp,
        "rhs_jvp2": rhs_jvp2,
        "step_forward": step_forward,
        "step_vjp_diffrax": step_vjp(diffrax_step),
        "step_vjp_unrolled": step_vjp(unrolled_step),
        "step_vjp_reverse_stage_loop": step_vjp(reverse_loop_step),
    }
    result = {}
    for name, body in variants.items():
        fn = timed_loop(body)
        jax.block_until_ready(fn(state, cotangent))
        times = []
        for _ in range(5):
            start = time.perf_counter()
            jax.block_until_ready(fn(state, cotangent))
            times.append((time.perf_counter() - start) / REPEATS * 1e6)
        result[name + "_us"] = round(sorted(times)[2], 1)
    return result


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "run":
        print(json.dumps(run()))
        return
    commands = {"all cores": [sys.executable, __file__, "run"]}
    if shutil.which("taskset"):
        commands["pinned to core 0"] = ["taskset", "-c", "0", *commands["all cores"]]
    for label, command in commands.items():
        out = subprocess.run(command, capture_output=True, text=True, check=True)
        result = json.loads(out.stdout.strip().splitlines()[-1])
        print(json.dumps({"cores": label, **result}), flush=True)


if __name__ == "__main__":
    main()
