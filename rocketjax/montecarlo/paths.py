"""Dotted paths into a mission pytree: ``"rocket.stages[0].motor.thrust"``, ``"launch.elevation"``.

A path names one array leaf of a ``Mission`` by attribute names and tuple indices. It is how an
uncertainty source or a design-grid axis says which leaf it sets, in Python and in rocket files.
"""

import re

import jax
import numpy as np

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z_0-9]*)((?:\[\d+\])*)")


def parse(path: str) -> tuple:
    """``"a.b[1].c"`` -> ``("a", "b", 1, "c")``; raises ``ValueError`` on a malformed path."""
    tokens = []
    for part in path.split("."):
        match = _TOKEN.fullmatch(part)
        if match is None:
            raise ValueError(f"path {path!r}: {part!r} is not a name with optional [index]")
        tokens.append(match.group(1))
        tokens.extend(int(i) for i in re.findall(r"\[(\d+)\]", match.group(2)))
    return tuple(tokens)


def _step(node, token):
    if isinstance(token, int):
        return node[token]
    return getattr(node, token)


def getter(path: str):
    """A function ``tree -> node at path`` (usable as an ``equinox.tree_at`` ``where``)."""
    tokens = parse(path)

    def get(tree):
        node = tree
        for token in tokens:
            node = _step(node, token)
        return node

    return get


def leaf(tree, path: str):
    """The array leaf at ``path``; ``ValueError`` naming the path if it is missing or not an
    array leaf (a static field or a sub-tree)."""
    node = tree
    walked = []
    for token in parse(path):
        try:
            node = _step(node, token)
        except (AttributeError, IndexError, TypeError, KeyError):
            where = ".".join(str(t) for t in walked) or "the mission"
            raise ValueError(
                f"path {path!r}: {where} has no {'index' if isinstance(token, int) else 'field'} "
                f"{token!r}"
            ) from None
        walked.append(token)
    if not isinstance(node, jax.Array | np.ndarray):
        raise ValueError(
            f"path {path!r} names a {type(node).__name__}, not an array leaf (allowed: a "
            "numeric field of the mission)"
        )
    return node
