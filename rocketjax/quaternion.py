"""Unit-quaternion attitude algebra.

A quaternion ``q = [w, x, y, z]`` (scalar first) maps body-frame vectors to the ground frame:
``v_G = R(q) v_b``. Body frame b: x_b along the rocket axis toward the nose tip, y_b and z_b
completing a right-handed triad (z_b "down" at zero roll, as in aircraft axes). Euler angles are
the 3-2-1 (yaw psi, pitch theta, roll phi) sequence, R = Rz(psi) Ry(theta) Rx(phi); they are
outputs only, because they are singular at theta = +-90 deg (vertical flight).
"""

import jax.numpy as jnp


def multiply(p, q):
    """Hamilton product ``p ⊗ q``."""
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return jnp.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def normalize(q):
    return q / jnp.linalg.norm(q, axis=-1, keepdims=True)


def to_matrix(q):
    """Rotation matrix R (body -> ground) of a quaternion; normalises it first."""
    q = normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return jnp.stack(
        [
            jnp.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            jnp.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            jnp.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def from_euler(yaw, pitch, roll):
    """Quaternion of the 3-2-1 Euler angles (rad)."""
    cy, sy = jnp.cos(yaw / 2), jnp.sin(yaw / 2)
    cp, sp = jnp.cos(pitch / 2), jnp.sin(pitch / 2)
    cr, sr = jnp.cos(roll / 2), jnp.sin(roll / 2)
    return jnp.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=-1,
    )


def to_euler(q):
    """3-2-1 Euler angles (yaw, pitch, roll) in rad, each of shape ``q.shape[:-1]``."""
    r = to_matrix(q)
    pitch = jnp.arcsin(jnp.clip(-r[..., 2, 0], -1.0, 1.0))
    yaw = jnp.arctan2(r[..., 1, 0], r[..., 0, 0])
    roll = jnp.arctan2(r[..., 2, 1], r[..., 2, 2])
    return yaw, pitch, roll


def kinematics(q, omega_body, stabilisation_rate=1.0):
    """dq/dt for body rates ``omega_body`` (rad/s).

    ``q̇ = ½ q ⊗ [0, ω_b] + k (1 − |q|²) q``. The second term (rate ``k``, 1/s) pulls the norm
    back to 1 without touching the attitude (it is parallel to q, and all rotations are taken
    from the normalised q); it keeps integration error from accumulating in |q|.
    """
    omega_q = jnp.concatenate([jnp.zeros_like(omega_body[..., :1]), omega_body], axis=-1)
    norm_error = 1.0 - jnp.sum(q * q, axis=-1, keepdims=True)
    return 0.5 * multiply(q, omega_q) + stabilisation_rate * norm_error * q
