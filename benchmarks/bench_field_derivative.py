"""Benchmark: the cost of the right-hand side's derivatives against the right-hand side itself,
for one block of 100 members (the paper rocket at cants (0.5°, 0.1°), thrust misalignment draws,
the non-rolling state): the lower bound that any gradient through the solver pays.

Every Runge-Kutta stage of a derivative solve evaluates the field's derivative instead of the
field: forward mode (``jax.jacfwd`` over the two cants, or the forward sensitivity equations)
one JVP with two tangents, reverse mode one VJP (plus the forward pass, and the recomputation
between checkpoints). So, against the forward call, a gradient costs at least

    forward mode:  JVP(2 tangents) / field
    reverse mode:  1 + VJP / field          (every step checkpointed, nothing recomputed)

The field is evaluated ``--evals`` times inside one compiled ``fori_loop`` (so dispatch does not
count), in a burn phase and in a coast phase, at the launch state: this measures cost only (the
compiled field has no data-dependent branch, so its cost does not depend on the state).

    python benchmarks/bench_field_derivative.py
"""

import argparse
import json
import os
import statistics
import time

import jax

jax.config.update("jax_num_cpu_devices", 1)

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from rocketjax import dynamics, phases  # noqa: E402
from rocketjax.montecarlo.uncertainty import default_misalignment, split  # noqa: E402
from rocketjax.studies.paper import rocket as paper  # noqa: E402


def block(members):
    mission = paper.paper_mission()
    uncertainty = default_misalignment(2)
    draws = uncertainty.assign(mission, uncertainty.sample(jax.random.key(0), members, mission))
    shared, (varying,) = split(mission, draws)
    y0 = jax.vmap(lambda v: dynamics.initial_state(phases.member_mission(shared, v)))(varying)
    return shared, varying, jax.vmap(dynamics.non_rolling_state)(y0)


def variants(index, shared, varying, evals):
    field = phases._block_field(index, "non_rolling")
    cant0 = jnp.radians(jnp.array([0.5, 0.1]))

    def fc(y, cant):
        canted = eqx.tree_at(lambda m: m.rocket, shared, shared.rocket.with_cant(cant))
        return field(0.3, y, (canted, varying))

    small = 1e-12  # keeps the loop's state (and so every evaluation) dependent on the last

    def field_only(y):
        return jax.lax.fori_loop(0, evals, lambda i, y: y + small * fc(y, cant0), y)

    def jvp(y, tangents):
        def body(i, state):
            y, y_dot = state
            out, out_dot = jax.vmap(
                lambda yd, cd: jax.jvp(fc, (y, cant0), (yd, cd)), out_axes=(None, 0)
            )(y_dot, tangents)
            return y + small * out, y_dot + small * out_dot

        zero = jnp.zeros((tangents.shape[0],) + y.shape)
        return jax.lax.fori_loop(0, evals, body, (y, zero))

    def vjp(y):
        def body(i, state):
            y, cotangent = state
            out, pullback = jax.vjp(fc, y, cant0)
            y_bar, _ = pullback(cotangent)
            return y + small * out, cotangent + small * y_bar

        return jax.lax.fori_loop(0, evals, body, (y, jnp.ones_like(y)))

    return {
        "field": (jax.jit(field_only), ()),
        "jvp, 1 tangent": (jax.jit(jvp), (jnp.eye(2)[:1],)),
        "jvp, 2 tangents": (jax.jit(jvp), (jnp.eye(2),)),
        "value + vjp": (jax.jit(vjp), ()),
    }


def timed(fn, args, repeats):
    jax.block_until_ready(fn(*args))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(fn(*args))
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--members", type=int, default=100)
    parser.add_argument("--evals", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    shared, varying, y0 = block(args.members)
    for index, name in ((0, "burn 1"), (4, "coast 2")):
        rows = variants(index, shared, varying, args.evals)
        cost = {}
        for label, (fn, extra) in rows.items():
            seconds = timed(fn, (y0, *extra), args.repeats)
            cost[label] = seconds / args.evals
        base = cost["field"]
        print(
            json.dumps(
                {
                    "phase": name,
                    "members": args.members,
                    "us_per_eval": {k: round(v * 1e6, 2) for k, v in cost.items()},
                    "ratio_to_field": {k: round(v / base, 2) for k, v in cost.items()},
                    "bound_jacfwd_2": round(cost["jvp, 2 tangents"] / base, 2),
                    "bound_reverse": round(1 + cost["value + vjp"] / base, 2),
                    "cpu_count": os.cpu_count(),
                    "jax": jax.__version__,
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
