"""Matplotlib figures (Agg backend: files, no screen)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_flight(flights: dict, path, title="paper rocket"):
    """Trajectory (altitude, downrange, lateral), speed and spin rate versus time (the paper's
    Figs. 10 and 19-20) for ``flights = {label: Flight}``; writes a PNG to ``path``."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), constrained_layout=True)
    for label, flight in flights.items():
        t = np.asarray(flight.ts)
        p = np.asarray(flight.position_G)
        axes[0, 0].plot(t, np.asarray(flight.altitude) / 1e3, label=f"{label}: altitude")
        axes[0, 0].plot(t, p[:, 0] / 1e3, "--", label=f"{label}: downrange x_G")
        axes[0, 1].plot(t, p[:, 1] / 1e3, label=label)
        axes[1, 0].plot(t, np.asarray(flight.speed), label=label)
        axes[1, 1].plot(t, np.asarray(flight.omega_b)[:, 0], label=label)
    axes[0, 0].set(xlabel="t (s)", ylabel="km", title="altitude and downrange")
    axes[0, 1].set(xlabel="t (s)", ylabel="y_G (km)", title="lateral deflection")
    axes[1, 0].set(xlabel="t (s)", ylabel="m/s", title="speed")
    axes[1, 1].set(xlabel="t (s)", ylabel="rad/s", title="spin rate ω_x")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_release_points(cases: dict, path, title="payload release points and 95 % ellipses"):
    """Release points (x_G, y_G) with their 95 % ellipses for ``cases = {label: (outputs,
    cell)}`` (``batch.TrajectoryOutputs`` and the cell index); writes a PNG."""
    import jax.numpy as jnp

    from .dispersion import confidence_ellipse, ellipse_outline

    fig, ax = plt.subplots(figsize=(7.5, 6.5), constrained_layout=True)
    for label, (outputs, cell) in cases.items():
        ok = np.asarray(outputs.success[cell])
        points = np.asarray(outputs.release_position[cell, :, :2])[ok] / 1e3
        ellipse = confidence_ellipse(jnp.asarray(points * 1e3))
        outline = np.asarray(ellipse_outline(ellipse)) / 1e3
        line = ax.plot(
            outline[:, 0], outline[:, 1], label=f"{label}: {float(ellipse.area) / 1e6:.1f} km²"
        )[0]
        ax.scatter(points[:, 0], points[:, 1], s=8, color=line.get_color(), alpha=0.6)
    ax.set(xlabel="x_G downrange (km)", ylabel="y_G lateral (km)", title=title)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_single_case(flights: dict, path):
    """The paper's Figs. 19-24 for ``flights = {label: Flight}``: altitude, downrange, lateral
    deflection, speed, velocity-vector and body-axis deflection from the x_G-z_G plane, pitch
    angle and angle of attack versus time."""
    from .nominal import body_axis_deflection, velocity_deflection

    fig, axes = plt.subplots(4, 2, figsize=(11, 13), constrained_layout=True)
    panels = [
        ("altitude (km)", lambda f: np.asarray(f.altitude) / 1e3),
        ("downrange x_G (km)", lambda f: np.asarray(f.position_G)[:, 0] / 1e3),
        ("lateral deflection y_G (km)", lambda f: np.asarray(f.position_G)[:, 1] / 1e3),
        ("speed (m/s)", lambda f: np.asarray(f.speed)),
        ("velocity-vector deflection (deg)", lambda f: np.degrees(velocity_deflection(f))),
        ("body-axis deflection (deg)", lambda f: np.degrees(body_axis_deflection(f))),
        ("pitch angle (deg)", lambda f: np.degrees(np.asarray(f.euler_angles[1]))),
        ("angle of attack (deg)", lambda f: np.degrees(np.asarray(f.alpha))),
    ]
    for ax, (label, get) in zip(axes.flat, panels, strict=True):
        for name, flight in flights.items():
            ax.plot(np.asarray(flight.ts), get(flight), label=name, lw=1)
        ax.set(xlabel="t (s)", ylabel=label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[3, 1].set_xlim(0, 40)
    fig.suptitle("single case: φ1 = 0.2°, φ2 = 0.3°, θ1 = −70°, θ2 = −50° (Figs. 19-24)")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_fin_study(study: dict, path):
    """Ellipse area versus δ1 (δ2 = 0) for each fin size, raw and normalised (Fig. 26)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    for label, s in study.items():
        area = np.asarray(s["area_km2"])
        axes[0].plot(s["cant1_deg"], area, "o-", label=f"{label} fins (x{s['scale']:g})")
        axes[1].plot(s["max_spin_burn1_rad_s"], area / area[0], "o-", label=label)
    axes[0].set(xlabel="δ1 (deg)", ylabel="95 % ellipse area (km²)", title="area vs δ1, δ2 = 0")
    axes[1].set(
        xlabel="max spin in burn 1 (rad/s)", ylabel="area / area at δ1 = 0", title="normalised"
    )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
