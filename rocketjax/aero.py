"""Aerodynamic coefficient tables and the paper's Eq. (1).

Conventions (body axes, x_b toward the nose). The air-relative velocity at the table's reference
point is v = (u, v_y, v_z), V = |v|, crossflow v_perp = (0, v_y, v_z), total angle of attack
alpha = atan2(|v_perp|, u), e_perp = v_perp / |v_perp|, dynamic pressure q = rho V^2 / 2, Mach
M = V / a, S and l the reference area and length, and omega* = omega l / (2 V). Then

* axial force ``F_x = -q S C_x``, with
  ``C_x = C_x0^f + C_x0^p + C_x0^b [motor off] + C_xi_alpha alpha^2
  + sum_k C_xi_delta,k delta_k^2``
  and the friction ``C_x0^f = max(friction_factor (M / (q friction_length))^0.2
  friction_mach_factor(M), c_x0_friction_rough(M))`` (q in Pa): Fleeman's turbulent law times
  the compressibility ratio of turbulent friction, floored at the fully rough value (both
  columns from ``rocketjax_panel.drag``; tables without them load as 1 and 0);
* normal force ``F_perp = -q S (C_z_alpha alpha e_perp + C_z_omega (l / 2V) (x_b x omega))``:
  C_z_alpha > 0 opposes the crossflow (the usual C_N_alpha); C_z_omega is the usual C_Nq;
* moment about the reference point
  ``M = q S l (m_y_alpha alpha (e_perp x x_b) + m_y_omega omega*_perp
  + (m_x_omega omega*_x + sum_k m_x_delta,k delta_k) x_b)``: m_y_alpha is C_m_alpha (nose-up
  positive, < 0 stable), m_y_omega is C_mq (< 0 damps), m_x_omega is C_lp (< 0 damps), m_x_delta,k
  the roll moment per radian of cant of fin set k.

The dynamics evaluate the velocity at the reference point (CM velocity plus omega x r), so the
tables' moments about ``reference_station`` are transferred exactly (for quasi-steady linear
aerodynamics) to the current centre of mass by ``r x F``.
Outside the table's Mach range each coefficient is held at its end value.
"""

import json

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._validate import _concrete

_FIELDS_1D = (
    "c_x0_pressure",
    "c_x0_base",
    "c_xi_alpha",
    "c_z_alpha",
    "c_z_omega",
    "m_y_alpha",
    "m_y_omega",
    "m_x_omega",
    "friction_mach_factor",
    "c_x0_friction_rough",
)
#: 1-D fields added after the first tables, with the values that reproduce those tables.
_FIELD_DEFAULTS = {"friction_mach_factor": 1.0, "c_x0_friction_rough": 0.0}
_FIELDS_PER_FIN_SET = ("c_xi_delta", "m_x_delta")
_SCALARS = (
    "friction_factor",
    "friction_length",
    "reference_area",
    "reference_length",
    "reference_station",
)

# Small floors that keep the formulas and their gradients finite at zero airspeed (launch).
_TINY_SPEED = 1e-9  # m/s
_TINY_PRESSURE = 1e-12  # Pa


class AeroTable(eqx.Module):
    """Mach-indexed coefficients of one flight configuration (see the module docstring)."""

    mach: Float[Array, " n"]
    c_x0_pressure: Float[Array, " n"]
    c_x0_base: Float[Array, " n"]
    c_xi_alpha: Float[Array, " n"]
    c_xi_delta: Float[Array, "n f"]
    c_z_alpha: Float[Array, " n"]
    c_z_omega: Float[Array, " n"]
    m_y_alpha: Float[Array, " n"]
    m_y_omega: Float[Array, " n"]
    m_x_omega: Float[Array, " n"]
    m_x_delta: Float[Array, "n f"]
    friction_mach_factor: Float[Array, " n"]
    c_x0_friction_rough: Float[Array, " n"]
    friction_factor: Float[Array, ""]
    friction_length: Float[Array, ""]
    reference_area: Float[Array, ""]
    reference_length: Float[Array, ""]
    reference_station: Float[Array, ""]

    def __check_init__(self):
        mach = _concrete(self.mach)
        if mach is None:
            return
        n = mach.shape[0]
        if mach.ndim != 1 or n < 2 or np.any(np.diff(mach) <= 0):
            raise ValueError(
                "AeroTable.mach must be a strictly increasing 1-D grid of >= 2 points"
            )
        for name in _FIELDS_1D:
            if np.shape(getattr(self, name)) != (n,):
                raise ValueError(
                    f"AeroTable.{name} has shape {np.shape(getattr(self, name))}; "
                    f"expected ({n},) like AeroTable.mach"
                )
        for name in _FIELDS_PER_FIN_SET:
            shape = np.shape(getattr(self, name))
            if len(shape) != 2 or shape[0] != n:
                raise ValueError(f"AeroTable.{name} has shape {shape}; expected ({n}, n_fin_sets)")
        for name in ("reference_area", "reference_length", "friction_length"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"AeroTable.{name} = {float(getattr(self, name))}; must be > 0")

    @property
    def num_fin_sets(self) -> int:
        return self.m_x_delta.shape[1]

    def interpolate(self, mach):
        """All Mach-dependent coefficients at ``mach`` (dict of arrays), linear, clamped."""
        columns = self.interpolate_columns(mach)
        return {
            name: value[0] if name in _FIELDS_1D else jnp.stack(value, axis=-1)
            for name, value in columns.items()
        }

    def interpolate_columns(self, mach):
        """As ``interpolate``, each coefficient as a list of its columns (one per fin set for
        the per-fin-set fields), every entry shaped like ``mach``."""
        values = _interpolate_packed(jnp.asarray(mach, dtype=float), self)
        out = {}
        start = 0
        for name in _FIELDS_1D + _FIELDS_PER_FIN_SET:
            width = 1 if name in _FIELDS_1D else self.num_fin_sets
            out[name] = [values[..., start + j] for j in range(width)]
            start += width
        return out

    def centre_of_pressure(self):
        """Centre-of-pressure station (m) at each Mach point."""
        return self.reference_station - self.m_y_alpha * self.reference_length / self.c_z_alpha


def _bracket(table: AeroTable, mach):
    """Bracketing rows of all coefficients side by side, their Mach values, and the clamped
    weight of the upper row."""
    grid = table.mach
    n = grid.shape[0]
    packed = jnp.concatenate(
        [getattr(table, name).reshape(n, -1) for name in _FIELDS_1D + _FIELDS_PER_FIN_SET], axis=1
    )  # loop-invariant inside a solve: XLA hoists it
    index = jnp.clip(jnp.searchsorted(grid, mach, method="compare_all") - 1, 0, n - 2)
    low, high = packed[index], packed[index + 1]
    mach_low, mach_high = grid[index], grid[index + 1]
    weight = jnp.clip((mach - mach_low) / (mach_high - mach_low), 0.0, 1.0)[..., None]
    return low, high, mach_low, mach_high, weight


def _interpolate_raw(mach, table):
    low, high, _, _, weight = _bracket(table, mach)
    return low + weight * (high - low)


# The derivative in Mach is the segment's slope (zero where clamped), given directly: reverse
# mode then needs one multiply-add instead of transposing the gather and the slices. Tangents of
# the table itself (sensitivities to the coefficients) go through ordinary AD.
@jax.custom_jvp
def _interpolate_packed(mach, table):
    return _interpolate_raw(mach, table)


def _is_symbolic_zero(x):
    return isinstance(x, jax.custom_derivatives.SymbolicZero)


def _interpolate_packed_jvp(primals, tangents):
    mach, table = primals
    mach_tangent, table_tangent = tangents
    low, high, mach_low, mach_high, weight = _bracket(table, mach)
    values = low + weight * (high - low)
    tangent = jnp.zeros_like(values)
    if not _is_symbolic_zero(mach_tangent):
        inside = (mach > table.mach[0]) & (mach < table.mach[-1])
        slope = jnp.where(inside[..., None], (high - low) / (mach_high - mach_low)[..., None], 0.0)
        tangent = tangent + slope * mach_tangent[..., None]
    leaves = jax.tree.leaves(table_tangent, is_leaf=_is_symbolic_zero)
    if not all(_is_symbolic_zero(leaf) for leaf in leaves):
        table_tangent = jax.tree.map(
            lambda t, p: jnp.zeros_like(p) if _is_symbolic_zero(t) else t,
            table_tangent,
            table,
            is_leaf=_is_symbolic_zero,
        )
        _, from_table = jax.jvp(lambda tb: _interpolate_raw(mach, tb), (table,), (table_tangent,))
        tangent = tangent + from_table
    return values, tangent


_interpolate_packed.defjvp(_interpolate_packed_jvp, symbolic_zeros=True)


def aero_loads(
    table: AeroTable, velocity_body, omega_body, density, speed_of_sound, cant, motor_on
):
    """Aerodynamic force (N) and moment about the table's reference point (N m), body axes.

    **Arguments:**
    - ``velocity_body``: air-relative velocity of the reference point, body axes, m/s.
    - ``omega_body``: body rates, rad/s.
    - ``density`` (kg/m^3), ``speed_of_sound`` (m/s) at the flight altitude.
    - ``cant``: cant of every fin set (rad), shape (n_fin_sets,).
    - ``motor_on``: 1.0 while this configuration's motor burns (no base drag), else 0.0.

    **Returns:** ``(force, moment, info)`` with ``info = {"alpha", "mach", "dynamic_pressure"}``.
    """
    force, moment, info = aero_loads_components(
        table,
        _components(velocity_body),
        _components(omega_body),
        density,
        speed_of_sound,
        _components(cant),
        motor_on,
    )
    return jnp.stack(force), jnp.stack(moment), info


def _components(vector):
    """The entries of a 1-D array as a tuple of scalars, by ``split``: its reverse-mode
    transpose is one concatenate, where entry-by-entry indexing transposes to a pad and an add
    per entry (see ``aero_loads_components``)."""
    if vector.shape[0] == 0:  # a rocket without fin sets: no cant angles
        return ()
    return tuple(part[0] for part in jnp.split(vector, vector.shape[0]))


def aero_loads_components(
    table: AeroTable, velocity_body, omega_body, density, speed_of_sound, cant, motor_on
):
    """``aero_loads`` on tuples (``velocity_body``, ``omega_body``: 3-tuples of scalars;
    ``cant``: a sequence of per-fin-set scalars); returns 3-tuples.

    Why tuples: under ``vmap`` over a block a ``(3,)`` vector is a ``(B, 3)`` array, and its
    component slices, ``cross`` and ``.at[].set`` transpose in reverse mode into pads and adds
    that XLA on CPU runs as many small kernels; on ``(B,)`` scalars the same arithmetic
    differentiates into a few fused loops. Measured on 100 members (five runs): 9-11 us forward
    and 27-38 us for value + VJP, against 14.9 and 95 us for the ``(3,)``-array form
    (``benchmarks/RESULTS.md``)."""
    u, v_y, v_z = velocity_body
    roll_rate, pitch_rate, yaw_rate = omega_body
    cross_speed = jnp.sqrt(v_y * v_y + v_z * v_z + _TINY_SPEED**2)
    speed2 = u * u + cross_speed * cross_speed
    speed = jnp.sqrt(speed2)
    alpha = jnp.arctan2(cross_speed, u)
    alpha_per_cross_speed = alpha / cross_speed  # alpha e_perp = alpha_per_cross_speed * v_perp
    mach = speed / speed_of_sound
    c = table.interpolate_columns(mach)
    area, length = table.reference_area, table.reference_length
    half_rho_s = 0.5 * density * area
    dynamic_pressure = 0.5 * density * speed2

    # q^0.8 (M / l)^0.2 as one exp of logs: on CPU XLA's float power costs about twice an exp
    # and a log (benchmarks/bench_elementwise.py)
    turbulent = jnp.exp(
        0.8 * jnp.log(dynamic_pressure + _TINY_PRESSURE)
        + 0.2 * jnp.log((mach + _TINY_SPEED) / table.friction_length)
    )
    friction = jnp.maximum(
        table.friction_factor * turbulent * c["friction_mach_factor"][0],
        dynamic_pressure * c["c_x0_friction_rough"][0],
    )
    c_x_rest = (
        c["c_x0_pressure"][0]
        + c["c_x0_base"][0] * (1.0 - motor_on)
        + c["c_xi_alpha"][0] * alpha**2
        + sum(ck * dk**2 for ck, dk in zip(c["c_xi_delta"], cant, strict=True))
    )
    axial = -(area * friction + dynamic_pressure * area * c_x_rest)

    # x_b x omega = (0, -r, q); q S l (l / 2V) = rho V S l^2 / 4: the rate terms carry V, not
    # 1/V (finite at launch).
    rate_scale = half_rho_s * speed * length / 2.0
    lift = half_rho_s * speed2 * c["c_z_alpha"][0] * alpha_per_cross_speed
    rate_force = rate_scale * c["c_z_omega"][0]
    force = (axial, -(lift * v_y - rate_force * yaw_rate), -(lift * v_z + rate_force * pitch_rate))

    # pitch axis v_perp x x_b = (0, v_z, -v_y)
    pitching = half_rho_s * speed2 * length * c["m_y_alpha"][0] * alpha_per_cross_speed
    damping = rate_scale * length * c["m_y_omega"][0]
    roll = (
        half_rho_s
        * speed2
        * length
        * sum(ck * dk for ck, dk in zip(c["m_x_delta"], cant, strict=True))
        + rate_scale * length * c["m_x_omega"][0] * roll_rate
    )
    moment = (roll, pitching * v_z + damping * pitch_rate, -pitching * v_y + damping * yaw_rate)
    info = {"alpha": alpha, "mach": mach, "dynamic_pressure": dynamic_pressure}
    return force, moment, info


def load_aero_table(path) -> AeroTable:
    """Load an ``.npz`` table written by ``rocketjax_panel.save_table``."""
    data = np.load(path, allow_pickle=False)
    kwargs = {
        name: jnp.asarray(data[name])
        if name in data.files
        else jnp.full(data["mach"].shape, _FIELD_DEFAULTS[name])
        for name in ("mach",) + _FIELDS_1D + _FIELDS_PER_FIN_SET + _SCALARS
        if name in data.files or name in _FIELD_DEFAULTS
    }
    return AeroTable(**kwargs)


def table_provenance(path) -> dict:
    data = np.load(path, allow_pickle=False)
    return json.loads(str(data["provenance"])) if "provenance" in data else {}
