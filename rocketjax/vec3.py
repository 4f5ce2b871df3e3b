"""Three-vectors as tuples of scalar arrays, for reverse-mode-friendly hot-path code.

Under ``vmap`` over a block of trajectories a ``(3,)`` vector becomes a ``(B, 3)`` array, and
every component access, ``cross`` or ``.at[].set`` is a strided slice or a scatter; their
transposes in reverse mode are pads and adds that XLA on CPU runs as many small kernels.
Written on tuples of ``(B,)`` scalars the same arithmetic differentiates into a few fused loops:
``aero.aero_loads`` on 100 members: 9.6 us forward and 27 us for value and VJP, against 14.9
and 95 us for the ``(3,)``-array form (``benchmarks/RESULTS.md``).
"""

import jax.numpy as jnp


def unstack(vector):
    """The entries of a 1-D array as a tuple of scalars.

    By ``split``, whose transpose in reverse mode is one concatenate; indexing entry by entry
    transposes to one pad and add per entry."""
    return tuple(part[0] for part in jnp.split(vector, vector.shape[0]))


def stack(vector):
    """A tuple of scalars as a 1-D array."""
    return jnp.stack(vector)
