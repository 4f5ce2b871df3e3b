"""Wall-time benchmark: one two-stage sounding-rocket flight (0-100 s) in RocketPy.

Measures how long RocketPy takes to simulate ONE complete two-stage flight of
a sounding rocket like the one below, from launch to t = 100 s, with RocketPy's
default integrator settings (LSODA, rtol=1e-6) and the standard atmosphere:

* Flight 1 (stack, 92 kg, 4.0 m): 19.3 kN for 2.8 s from a 5 m rail at
  85 deg, ending at booster burnout/separation (t = 2.8 s).
* Flight 2 (stage 2 alone, 37 kg, 3.0 m): starts from Flight 1's last state
  (``initial_solution=flight1``), coasts until its motor ignites at 20.8 s
  (``burn_time=(20.8, 25.4)``, 5.95 kN), then flies to t = 100 s.

The timed part of each repetition is building the two Rocket/SolidMotor
objects and constructing both ``Flight`` objects (which is where RocketPy
integrates); imports and the one-time ``Environment`` setup are excluded.
The median of 5 repetitions is printed as one JSON line.

RocketPy lives in its own virtual environment, which the script creates and fills itself
(``pip install rocketpy==1.13.0`` from the package index) on its first run, then re-runs itself
inside it:

    python benchmarks/bench_rocketpy.py [--venv DIR]

The folder is ``--venv DIR``, else the environment variable ``ROCKETJAX_ROCKETPY_VENV``, else
``build/rocketpy-venv`` under the repository (ignored by git).
"""

import argparse
import importlib.metadata
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROCKETPY_REQUIREMENT = "rocketpy==1.13.0"
DEFAULT_VENV = Path(__file__).resolve().parents[1] / "build" / "rocketpy-venv"
N_REPEAT = 5
RAIL_LENGTH = 5.0  # m
T_SEP = 2.8  # s, stage-1 burnout = separation
T_END = 100.0  # s


def motor(thrust, burn_time, m_prop, r_out, r_in, length, nozzle):
    """Constant-thrust single tube grain; all dry mass is carried by the Rocket."""
    from rocketpy import SolidMotor

    rho = m_prop / (math.pi * (r_out**2 - r_in**2) * length)
    return SolidMotor(
        thrust_source=thrust, burn_time=burn_time, dry_mass=0.0, dry_inertia=(0, 0, 0),
        center_of_dry_mass_position=0.0, nozzle_radius=nozzle, throat_radius=nozzle / 2,
        grain_number=1, grain_density=rho, grain_outer_radius=r_out,
        grain_initial_inner_radius=r_in, grain_initial_height=length, grain_separation=0.0,
        grains_center_of_mass_position=length / 2,  # measured from the nozzle exit
        coordinate_system_orientation="nozzle_to_combustion_chamber"
    )  # fmt: skip


def rocket(radius, dry_mass, cm, ixx, iyy):
    """Dry rocket, positions measured from the nose tip, constant drag coefficients."""
    from rocketpy import Rocket

    return Rocket(
        radius=radius, mass=dry_mass, inertia=(iyy, iyy, ixx), power_off_drag=0.45,
        power_on_drag=0.35, center_of_mass_without_motor=cm,
        coordinate_system_orientation="nose_to_tail"
    )  # fmt: skip


def build_stack():
    """Stage 1 + stage 2 stacked: 4.0 m, 63 kg dry + 29 kg stage-1 propellant = 92 kg."""
    r = rocket(0.235 / 2, 63.0, 2.46, 0.53, 82.0)
    r.add_motor(motor(19300.0, T_SEP, 29.0, 0.1125, 0.0644, 0.62, 0.08), position=4.0)
    r.add_nose(length=0.5, kind="ogive", position=0.0, base_radius=0.06)
    # 0.12 -> 0.235 m shoulder where the booster starts (3.0 m from the tip)
    r.add_tail(top_radius=0.06, bottom_radius=0.235 / 2, length=0.1, position=3.0)
    r.add_trapezoidal_fins(4, 0.25, 0.15, 0.22, position=3.75, sweep_angle=24.4)
    return r


def build_stage2():
    """Stage 2 alone: 3.0 m, 22.3 kg dry + 14.7 kg propellant, ignites 18 s after separation."""
    r = rocket(0.06, 22.3, 1.44, 0.07, 16.6)
    burn = (T_SEP + 18.0, T_SEP + 18.0 + 4.6)  # Flight time is absolute: 20.8 s -> 25.4 s
    r.add_motor(motor(5950.0, burn, 14.7, 0.055, 0.0352, 1.5, 0.045), position=3.0)
    r.add_nose(length=0.5, kind="ogive", position=0.0)
    r.add_trapezoidal_fins(4, 0.15, 0.15, 0.15, position=2.65, sweep_angle=45.0)
    return r


def fly(env):
    """Build both rockets and fly launch -> separation -> t = 100 s."""
    from rocketpy import Flight

    stack, stage2 = build_stack(), build_stage2()
    t0 = time.perf_counter()
    f1 = Flight(stack, env, RAIL_LENGTH, inclination=85.0, heading=0.0, max_time=T_SEP)
    f2 = Flight(stage2, env, RAIL_LENGTH, initial_solution=f1, max_time=T_END)
    return f1, f2, time.perf_counter() - t0


def n_evals(flight):
    """Total RHS evaluations (the per-phase counters are cumulative)."""
    return int(sum(d for d in flight.function_evaluations_per_time_step if d > 0))


def venv_python(venv: Path) -> Path:
    """The venv's interpreter, after creating the venv and installing RocketPy if needed."""
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    if not python.exists():
        print(f"creating {venv} and installing {ROCKETPY_REQUIREMENT}", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    check = [str(python), "-c", "import rocketpy"]
    if subprocess.run(check, capture_output=True).returncode != 0:
        install = [str(python), "-m", "pip", "install", "--quiet", ROCKETPY_REQUIREMENT]
        subprocess.run(install, check=True)
    return python


def main():
    from rocketpy import Environment

    env = Environment(latitude=0.0, longitude=0.0, elevation=0.0)
    env.set_atmospheric_model(type="standard_atmosphere")

    totals, flights_only = [], []
    for _ in range(N_REPEAT):
        t0 = time.perf_counter()
        f1, f2, t_flights = fly(env)
        totals.append(time.perf_counter() - t0)
        flights_only.append(t_flights)

    t, x, y, z = f2.solution[-1][:4]
    result = {
        "rocketpy_version": importlib.metadata.version("rocketpy"),
        "n_repeat": N_REPEAT,
        "median_wall_s": statistics.median(totals),  # rocket build + both Flights
        "median_flights_only_s": statistics.median(flights_only),
        "t_end_s": float(t),
        "altitude_m": float(z - env.elevation),
        "downrange_m": float(math.hypot(x, y)),
        "separation_altitude_m": float(f1.solution[-1][3] - env.elevation),
        "solver_steps": len(f1.solution) + len(f2.solution) - 2,
        "function_evaluations": n_evals(f1) + n_evals(f2),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--venv",
        type=Path,
        default=Path(os.environ.get("ROCKETJAX_ROCKETPY_VENV", DEFAULT_VENV)),
        help="virtual environment for RocketPy (default: $ROCKETJAX_ROCKETPY_VENV or "
        "build/rocketpy-venv in the repository); created on first use",
    )
    parser.add_argument("--in-venv", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.in_venv:
        main()
    else:
        python = venv_python(args.venv.resolve())
        command = [str(python), str(Path(__file__).resolve()), "--in-venv"]
        sys.exit(subprocess.run(command).returncode)
