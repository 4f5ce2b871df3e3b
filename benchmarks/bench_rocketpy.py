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

Run it (RocketPy lives in its own venv, not in the project's):

    /work/rpvenv/bin/pip install rocketpy==1.13.0
    /work/rpvenv/bin/python benchmarks/bench_rocketpy.py
"""

import importlib.metadata
import json
import math
import statistics
import time

from rocketpy import Environment, Flight, Rocket, SolidMotor

N_REPEAT = 5
RAIL_LENGTH = 5.0  # m
T_SEP = 2.8  # s, stage-1 burnout = separation
T_END = 100.0  # s


def grain_density(mass, r_out, r_in, length):
    return mass / (math.pi * (r_out**2 - r_in**2) * length)


def build_stack():
    """Stage 1 + stage 2 stacked; positions measured from the nose tip."""
    motor = SolidMotor(
        thrust_source=19300.0,
        burn_time=T_SEP,
        dry_mass=0.0,
        dry_inertia=(0, 0, 0),
        center_of_dry_mass_position=0.0,
        nozzle_radius=0.08,
        throat_radius=0.04,
        grain_number=1,
        grain_density=grain_density(29.0, 0.1125, 0.0644, 0.62),
        grain_outer_radius=0.1125,
        grain_initial_inner_radius=0.0644,
        grain_initial_height=0.62,
        grain_separation=0.0,
        grains_center_of_mass_position=0.31,  # above the nozzle
        coordinate_system_orientation="nozzle_to_combustion_chamber",
    )
    rocket = Rocket(
        radius=0.235 / 2,
        mass=63.0,
        inertia=(82.0, 82.0, 0.53),
        power_off_drag=0.45,
        power_on_drag=0.35,
        center_of_mass_without_motor=2.46,
        coordinate_system_orientation="nose_to_tail",
    )
    rocket.add_motor(motor, position=4.0)  # nozzle at the base
    rocket.add_nose(length=0.5, kind="ogive", position=0.0, base_radius=0.06)
    rocket.add_tail(
        top_radius=0.06, bottom_radius=0.235 / 2, length=0.1, position=3.0
    )  # 0.12 -> 0.235 m shoulder at the interstage
    rocket.add_trapezoidal_fins(
        n=4, root_chord=0.25, tip_chord=0.15, span=0.22, position=4.0 - 0.25, sweep_angle=24.4
    )
    return rocket


def build_stage2():
    """Stage 2 alone (3.0 m); motor ignites at 20.8 s (18 s coast)."""
    motor = SolidMotor(
        thrust_source=5950.0,
        burn_time=(T_SEP + 18.0, T_SEP + 18.0 + 4.6),
        dry_mass=0.0,
        dry_inertia=(0, 0, 0),
        center_of_dry_mass_position=0.0,
        nozzle_radius=0.045,
        throat_radius=0.02,
        grain_number=1,
        grain_density=grain_density(14.7, 0.055, 0.0352, 1.5),
        grain_outer_radius=0.055,
        grain_initial_inner_radius=0.0352,
        grain_initial_height=1.5,
        grain_separation=0.0,
        grains_center_of_mass_position=0.75,
        coordinate_system_orientation="nozzle_to_combustion_chamber",
    )
    rocket = Rocket(
        radius=0.06,
        mass=22.3,
        inertia=(16.6, 16.6, 0.07),
        power_off_drag=0.45,
        power_on_drag=0.35,
        center_of_mass_without_motor=1.44,
        coordinate_system_orientation="nose_to_tail",
    )
    rocket.add_motor(motor, position=3.0)
    rocket.add_nose(length=0.5, kind="ogive", position=0.0)
    rocket.add_trapezoidal_fins(
        n=4, root_chord=0.15, tip_chord=0.15, span=0.15, position=2.65, sweep_angle=45.0
    )
    return rocket


def fly(env):
    stack, stage2 = build_stack(), build_stage2()
    t0 = time.perf_counter()
    f1 = Flight(
        rocket=stack,
        environment=env,
        rail_length=RAIL_LENGTH,
        inclination=85.0,
        heading=0.0,
        max_time=T_SEP,
    )
    f2 = Flight(
        rocket=stage2,
        environment=env,
        rail_length=RAIL_LENGTH,
        initial_solution=f1,
        max_time=T_END,
    )
    return f1, f2, time.perf_counter() - t0


def main():
    env = Environment(latitude=0.0, longitude=0.0, elevation=0.0)
    env.set_atmospheric_model(type="standard_atmosphere")

    totals, flights_only = [], []
    for _ in range(N_REPEAT):
        t0 = time.perf_counter()
        f1, f2, t_flights = fly(env)
        totals.append(time.perf_counter() - t0)
        flights_only.append(t_flights)

    t, x, y, z = f2.solution[-1][:4]
    print(
        json.dumps(
            {
                "rocketpy_version": importlib.metadata.version("rocketpy"),
                "n_repeat": N_REPEAT,
                "median_wall_s": statistics.median(totals),
                "median_flight_objects_only_s": statistics.median(flights_only),
                "t_end_s": float(t),
                "altitude_m": float(z - env.elevation),
                "downrange_m": float(math.hypot(x, y)),
                "stage1_burnout_altitude_m": float(f1.solution[-1][3] - env.elevation),
                "solver_steps": len(f1.solution) - 1 + len(f2.solution) - 1,
                "function_evaluations": int(
                    sum(f1.function_evaluations) + sum(f2.function_evaluations)
                ),
            }
        )
    )


if __name__ == "__main__":
    main()
