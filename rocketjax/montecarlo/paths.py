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


def split_element(tree, path: str):
    """``(leaf path, element index)`` of ``path``: a path may go on past an array leaf with
    indices into it (``"rocket.stages[0].fin_cants[1]"``, ``"timeline.ignition_delays[0]"``);
    the index is ``()`` for a whole leaf. ``ValueError`` naming the path if it is not a leaf or
    an element of one."""
    tokens = parse(path)
    node = tree
    for position, token in enumerate(tokens):
        if isinstance(node, jax.Array | np.ndarray):
            rest = tokens[position:]
            if not all(isinstance(t, int) for t in rest) or len(rest) > np.ndim(node):
                raise ValueError(f"path {path!r}: {rest} does not index the array leaf")
            shape = np.shape(node)
            for t, size in zip(rest, shape, strict=False):
                if t >= size:
                    raise ValueError(
                        f"path {path!r}: index {t} is outside the leaf's shape {shape}"
                    )
            return _join(tokens[:position]), tuple(rest)
        try:
            node = _step(node, token)
        except (AttributeError, IndexError, TypeError, KeyError):
            where = _join(tokens[:position]) or "the mission"
            kind = "index" if isinstance(token, int) else "field"
            raise ValueError(f"path {path!r}: {where} has no {kind} {token!r}") from None
    leaf(tree, path)  # raises if the path ends on something that is not an array leaf
    return path, ()


def _join(tokens) -> str:
    out = ""
    for t in tokens:
        out += f"[{t}]" if isinstance(t, int) else (f".{t}" if out else t)
    return out
