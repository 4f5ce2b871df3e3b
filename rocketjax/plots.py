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
