"""Benchmark: the cost of XLA's elementwise functions on CPU, float64, per element.

Each function runs 20 times over 160,000 elements inside one compiled loop (so dispatch does not
count); nanoseconds per element, fastest of 7. It shows why the right-hand side writes a float
power x^a as exp(a log x): XLA lowers the power to a scalar libm call per element, while exp and
log are vectorised polynomial approximations.

    python benchmarks/bench_elementwise.py
"""

import json
import os
import time

import jax

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_num_cpu_devices", 1)

import jax.numpy as jnp  # noqa: E402

FUNCTIONS = {
    "x + y": lambda x, y: x + y,
    "y / x": lambda x, y: y / x,
    "sqrt(x)": lambda x, y: jnp.sqrt(x),
    "x ** 0.8": lambda x, y: x**0.8,
    "exp(0.8 log x)": lambda x, y: jnp.exp(0.8 * jnp.log(x)),
    "exp(y)": lambda x, y: jnp.exp(y),
    "log(x)": lambda x, y: jnp.log(x),
    "sin(y)": lambda x, y: jnp.sin(y),
    "atan2(y, x)": lambda x, y: jnp.arctan2(y, x),
    "atan(y / x)": lambda x, y: jnp.arctan(y / x),
}
SIZE, TRIPS, REPEATS = 160_000, 20, 7


def main():
    x = jnp.linspace(1.0, 3e4, SIZE)
    y = jnp.linspace(-1.0, 2.0, SIZE)
    compiled = {}
    for name, fn in FUNCTIONS.items():

        def loop(x, y, fn=fn):
            body = lambda i, a: a + 1e-9 * fn(x + a, y)  # noqa: E731
            return jax.lax.fori_loop(0, TRIPS, body, jnp.zeros_like(x))

        compiled[name] = jax.jit(loop).lower(x, y).compile()
    times = {name: [] for name in compiled}
    for _ in range(REPEATS):  # interleaved: every function sees the same machine state
        for name, fn in compiled.items():
            start = time.perf_counter()
            jax.block_until_ready(fn(x, y))
            times[name].append((time.perf_counter() - start) / (TRIPS * SIZE) * 1e9)
    row = {name: round(min(t), 2) for name, t in times.items()}
    print(json.dumps({"ns_per_element": row, "cpu_count": os.cpu_count(), "jax": jax.__version__}))


if __name__ == "__main__":
    main()
