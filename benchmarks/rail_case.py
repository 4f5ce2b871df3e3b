"""The paper rocket with and without a launch rail: the single case of the paper's Figs. 19-22
and the 95 % ellipse areas (100 draws, seed 0) without cant and at δ1 = 0.5°.

    python benchmarks/rail_case.py [--rail 3.0]

The paper describes no rail (rocketjax's default, ``Launch(rail_length=0)``); this script shows
how much the results depend on that choice (README, "Results against the paper"). About 1 min
on 2 cores.
"""

import argparse
import math

import equinox as eqx
import numpy as np

from rocketjax import flight_summary as nominal
from rocketjax.mission import Launch
from rocketjax.studies.paper import published as paper_results
from rocketjax.studies.paper.study import paper_flight_mission
from rocketjax.studies.paper.study import run_cant_dispersion as run_dispersion


def with_rail(mission, rail):
    launch = mission.launch
    new = Launch(
        elevation=launch.elevation,
        azimuth=launch.azimuth,
        roll=launch.roll,
        initial_body_rates=launch.initial_body_rates,
        rail_length=rail,
    )
    return eqx.tree_at(lambda m: m.launch, mission, new)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rail", type=float, default=3.0, help="rail length (m)")
    rail = parser.parse_args().rail
    case = paper_results.SINGLE_CASE
    for length in (0.0, rail):
        single = {}
        for label, cant in [("non-spinning", 0.0), ("spinning", 0.5)]:
            mission = paper_flight_mission(
                cant,
                cant,
                case["phi1_deg"],
                case["theta1_deg"],
                case["phi2_deg"],
                case["theta2_deg"],
            )
            flight = nominal.fly(with_rail(mission, length))
            flight.check()
            single[label] = (
                abs(float(flight.position_G[-1, 1])) / 1e3,
                abs(math.degrees(float(nominal.velocity_deflection(flight)[-1]))),
            )
            if label == "non-spinning":
                i = int(np.argmin(np.abs(np.asarray(flight.ts) - 0.5)))
                early = math.degrees(float(nominal.body_axis_deflection(flight)[i]))
                speed = float(flight.speed[i])
        mission = with_rail(paper_flight_mission(), length)
        _, cells = run_dispersion(mission, [[0.0, 0.0], [0.5, 0.0]], 100, seed=0)
        a0, a1 = (c["ellipse"]["area_km2"] for c in cells)
        print(
            f"rail {length:.1f} m: single case lateral {single['non-spinning'][0]:.1f} / "
            f"{single['spinning'][0]:.1f} km, velocity deflection {single['non-spinning'][1]:.1f}"
            f" / {single['spinning'][1]:.1f} deg (non-spinning / spinning, paper 7.7 / 5.1 km, "
            f"27 / 21.5 deg); area {a0:.1f} km² at (0, 0), {a1:.1f} km² at δ1 = 0.5° "
            f"(normalised {a1 / a0:.2f}; paper 167.8 km², 0.51); non-spinning body-axis "
            f"deflection at 0.5 s {abs(early):.1f} deg at {speed:.0f} m/s"
        )


if __name__ == "__main__":
    main()
