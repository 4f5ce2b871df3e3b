"""Uncertainty specifications and batched missions.

An ``Uncertainty`` is a tuple of named ``Source``s; each sets one mission leaf (named by a
dotted path, see ``paths``) from a distribution, or (``ThrustMisalignment``) the misalignment of
every stage's motor. ``Uncertainty.sample(key, n)`` draws standardised numbers (common random
numbers: they do not depend on any distribution parameter); ``Uncertainty.assign(mission,
draws)`` maps them to leaf values, differentiably in the mission and in the distributions'
parameters. Source ``i`` draws from ``jax.random.fold_in(key, i)``, except source 0, which draws
from ``key`` itself (so a single-source study is seeded exactly by ``jax.random.key(seed)``);
switching a source off (``only``) keeps every other source's draws.

``Assignments`` (paths and value arrays with a leading axis) are what the batch solver takes, for
the Monte Carlo draws and for the cells of a design grid alike.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from . import paths as mission_paths
from .distributions import AbstractDistribution, ThrustMisalignment

MISALIGNMENT = "misalignment"


def misalignment_paths(stage: int) -> tuple[str, str]:
    """Paths of stage ``stage``'s misalignment angle and azimuth."""
    motor = f"rocket.stages[{stage}].motor"
    return f"{motor}.thrust_misalignment", f"{motor}.thrust_misalignment_azimuth"


class Assignments(eqx.Module):
    """Values for mission leaves: ``values[i]`` (n, ...) for the leaf at ``paths[i]``; member
    (or cell) ``j`` of a batch takes ``values[i][j]``."""

    paths: tuple = eqx.field(static=True)
    values: tuple

    def __check_init__(self):
        if len(self.paths) != len(self.values):
            raise ValueError(
                f"Assignments: {len(self.paths)} paths but {len(self.values)} value arrays"
            )
        duplicates = sorted({p for p in self.paths if self.paths.count(p) > 1})
        if duplicates:
            raise ValueError(f"Assignments: paths {duplicates} are given more than once")
        sizes = {np.shape(v)[0] if np.ndim(v) else None for v in self.values}
        if len(sizes) > 1 or None in sizes:
            raise ValueError(
                f"Assignments: every value array needs the same leading (batch) axis; got "
                f"shapes {[np.shape(v) for v in self.values]}"
            )

    @property
    def size(self) -> int:
        return int(np.shape(self.values[0])[0]) if self.values else 0

    def _targets(self, mission):
        """{leaf path: [(element index, value)]} (index () for a whole leaf)."""
        targets = {}
        for path, value in zip(self.paths, self.values, strict=True):
            leaf_path, index = mission_paths.split_element(mission, path)
            targets.setdefault(leaf_path, []).append((index, value))
        return targets

    def check(self, mission) -> None:
        """Raise ``ValueError`` naming the path if a leaf is missing, a value's shape does not
        match the leaf's (or the element's) shape after the batch axis, or a leaf is set both
        whole and by elements."""
        for leaf_path, entries in self._targets(mission).items():
            leaf = mission_paths.leaf(mission, leaf_path)
            indices = [index for index, _ in entries]
            if () in indices and len(indices) > 1 or len(set(indices)) != len(indices):
                raise ValueError(f"{leaf_path}: set more than once (whole and by elements)")
            for index, value in entries:
                expected = tuple(np.shape(leaf)[len(index) :])
                if tuple(np.shape(value)[1:]) != expected:
                    name = leaf_path + "".join(f"[{i}]" for i in index)
                    raise ValueError(
                        f"{name}: values have shape {np.shape(value)}; expected (n,) + "
                        f"{expected} (the leaf's shape after the batch axis)"
                    )

    def spec(self, mission):
        """A bool pytree shaped like ``mission``: True at the assigned leaves."""
        falses = jax.tree.map(lambda _: False, mission)
        leaves = list(self._targets(mission))
        if not leaves:
            return falses
        return eqx.tree_at(_nodes(leaves), falses, (True,) * len(leaves))

    def batched(self, mission):
        """``mission`` with the assigned leaves replaced by their (n, ...) arrays (an element
        assignment fills the rest of its leaf with the nominal values)."""
        targets = self._targets(mission)
        if not targets:
            return mission
        values = []
        for leaf_path, entries in targets.items():
            if entries[0][0] == ():
                values.append(jnp.asarray(entries[0][1]))
                continue
            nominal = jnp.asarray(mission_paths.leaf(mission, leaf_path))
            full = jnp.broadcast_to(nominal, (self.size,) + nominal.shape)
            for index, value in entries:
                full = full.at[(slice(None),) + index].set(jnp.asarray(value))
            values.append(full)
        return eqx.tree_at(_nodes(list(targets)), mission, tuple(values))

    def take(self, index):
        """The assignments of members ``index`` (an index array or slice)."""
        return Assignments(self.paths, tuple(jnp.asarray(v)[index] for v in self.values))


def _nodes(leaf_paths):
    return lambda tree: tuple(mission_paths.getter(p)(tree) for p in leaf_paths)


def split(mission, *assignments):
    """``(shared, parts)``: the mission with every assigned leaf set to ``None``, and for each
    ``Assignments`` the mission-shaped tree of its batched leaves (``None`` elsewhere)."""
    specs = [a.spec(mission) for a in assignments]
    leaves = [set(a._targets(mission)) for a in assignments]
    overlap = [p for i, a in enumerate(leaves) for b in leaves[i + 1 :] for p in a & b]
    if overlap:
        raise ValueError(f"leaves {sorted(set(overlap))} are set by both a design grid and draws")
    batched = mission
    for a in assignments:
        batched = a.batched(batched)
    parts = []
    shared = batched
    for spec in specs:
        part, shared = eqx.partition(shared, spec, is_leaf=lambda x: x is None)
        parts.append(part)
    return shared, parts


class Source(eqx.Module):
    """One named source of uncertainty. ``path`` names the leaf (``None`` for
    ``ThrustMisalignment``, which sets every stage's motor); ``scale`` multiplies the drawn
    offset (0 switches the source off while keeping its draws: the error budget)."""

    name: str = eqx.field(static=True)
    distribution: AbstractDistribution | ThrustMisalignment
    path: str | None = eqx.field(static=True, default=None)
    scale: jax.Array = eqx.field(converter=jnp.asarray, default=1.0)

    def __check_init__(self):
        misalignment = isinstance(self.distribution, ThrustMisalignment)
        if misalignment and self.path is not None:
            raise ValueError(
                f"Source[{self.name}]: a ThrustMisalignment sets every motor; path must be None, "
                f"got {self.path!r}"
            )
        if not misalignment:
            if not isinstance(self.distribution, AbstractDistribution):
                raise ValueError(
                    f"Source[{self.name}].distribution = {self.distribution!r}; allowed: Normal, "
                    "TruncatedNormal, Uniform or ThrustMisalignment"
                )
            if self.path is None:
                raise ValueError(f"Source[{self.name}]: path is required")
            mission_paths.parse(self.path)

    def standard(self, key, num_draws: int, mission):
        if isinstance(self.distribution, ThrustMisalignment):
            return self.distribution.standard(key, num_draws)
        leaf_path, index = mission_paths.split_element(mission, self.path)
        leaf = mission_paths.leaf(mission, leaf_path)
        shape = (num_draws,) + tuple(np.shape(leaf)[len(index) :])
        return self.distribution.standard(key, shape)

    def assign(self, mission, standard) -> tuple[list, list]:
        """(paths, values) of this source for the standardised draws ``standard``."""
        dist = self.distribution
        if isinstance(dist, ThrustMisalignment):
            n_stages = mission.rocket.num_stages
            if dist.num_stages != n_stages:
                raise ValueError(
                    f"Source[{self.name}]: ThrustMisalignment.angle_std has {dist.num_stages} "
                    f"entries; the rocket has {n_stages} stages"
                )
            phi, theta = dist.angles(standard)
            phi = phi * self.scale
            paths, values = [], []
            for k in range(n_stages):
                paths.extend(misalignment_paths(k))
                values.extend([phi[:, k], theta[:, k]])
            return paths, values
        leaf_path, index = mission_paths.split_element(mission, self.path)
        nominal = jnp.asarray(mission_paths.leaf(mission, leaf_path))[index]
        offset = self.scale * dist.offsets(standard)
        value = nominal * (1.0 + offset) if dist.relative else nominal + offset
        return [self.path], [value]


class Uncertainty(eqx.Module):
    """Named sources of uncertainty (see the module docstring)."""

    sources: tuple = ()

    def __check_init__(self):
        names = [s.name for s in self.sources]
        for i, source in enumerate(self.sources):
            if not isinstance(source, Source):
                raise ValueError(f"Uncertainty.sources[{i}] = {source!r} is not a Source")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"Uncertainty: source names {duplicates} are used more than once")

    @property
    def names(self) -> tuple:
        return tuple(s.name for s in self.sources)

    def sample(self, key, num_draws: int, mission) -> tuple:
        """Standardised draws, one entry per source."""
        if num_draws < 1:
            raise ValueError(f"num_draws = {num_draws}; allowed: >= 1")
        return tuple(
            source.standard(key if i == 0 else jax.random.fold_in(key, i), num_draws, mission)
            for i, source in enumerate(self.sources)
        )

    def assign(self, mission, draws) -> Assignments:
        """Leaf values of every source for ``draws`` (from :meth:`sample`)."""
        paths, values = [], []
        for source, standard in zip(self.sources, draws, strict=True):
            p, v = source.assign(mission, standard)
            paths.extend(p)
            values.extend(v)
        return Assignments(tuple(paths), tuple(values))

    def only(self, names) -> "Uncertainty":
        """A copy with every source not in ``names`` switched off (scale 0, draws kept)."""
        names = {names} if isinstance(names, str) else set(names)
        unknown = sorted(names - set(self.names))
        if unknown:
            raise ValueError(f"Uncertainty.only: unknown sources {unknown}; have {self.names}")
        return Uncertainty(
            tuple(
                s if s.name in names else eqx.tree_at(lambda x: x.scale, s, jnp.zeros(()))
                for s in self.sources
            )
        )

    def misalignment_stages(self, stages) -> "Uncertainty":
        """A copy whose ``ThrustMisalignment`` sources act on the listed stages only (0-based)
        (the paper's per-stage decomposition)."""
        out = []
        for source in self.sources:
            dist = source.distribution
            if isinstance(dist, ThrustMisalignment):
                mask = jnp.asarray([1.0 if k in stages else 0.0 for k in range(dist.num_stages)])
                source = eqx.tree_at(
                    lambda s: s.distribution.stage_mask, source, mask, is_leaf=lambda x: x is None
                )
            out.append(source)
        return Uncertainty(tuple(out))


def default_misalignment(num_stages: int, std_deg: float = 0.1) -> Uncertainty:
    """Thrust misalignment of every stage, φ ~ N(0, ``std_deg``²), θ ~ U(0°, 180°): the default
    uncertainty of the CLI's dispersion commands when a rocket file gives none."""
    distribution = ThrustMisalignment(angle_std=[math.radians(std_deg)] * num_stages)
    return Uncertainty((Source(MISALIGNMENT, distribution),))


def from_specs(specs) -> Uncertainty:
    """An ``Uncertainty`` from a rocket file's parsed ``[[uncertainty]]`` entries
    (``rocketjax.io.uncertainty``: dicts with ``name``, ``path``, ``distribution`` and its
    parameters in SI units): ``normal`` (``std``), ``truncated_normal`` (``std``,
    ``limit_sigma``: bounds at ± that many σ), ``uniform`` (``half_width``: ± about the nominal),
    ``misalignment`` (``std`` per stage, ``azimuth_low``/``azimuth_high``)."""
    from .distributions import Normal, TruncatedNormal, Uniform

    sources = []
    for spec in specs:
        name, kind, relative = spec["name"], spec["distribution"], spec.get("relative", False)
        if kind == MISALIGNMENT:
            distribution = ThrustMisalignment(
                angle_std=spec["std"],
                azimuth_low=spec.get("azimuth_low", 0.0),
                azimuth_high=spec.get("azimuth_high", math.pi),
            )
            sources.append(Source(name, distribution))
            continue
        if kind == "normal":
            distribution = Normal(std=spec["std"], relative=relative)
        elif kind == "truncated_normal":
            bound = spec["limit_sigma"] * spec["std"]
            distribution = TruncatedNormal(
                std=spec["std"], low=-bound, high=bound, relative=relative
            )
        elif kind == "uniform":
            width = spec["half_width"]
            distribution = Uniform(low=-width, high=width, relative=relative)
        else:
            raise ValueError(
                f"uncertainty {name!r}: distribution {kind!r}; allowed: normal, "
                "truncated_normal, uniform, misalignment"
            )
        sources.append(Source(name, distribution, spec["path"]))
    return Uncertainty(tuple(sources))
