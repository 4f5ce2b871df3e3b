"""The paper's two-stage rocket (Table 1) with a documented mass model, and the Sect. 2.3.2
validation rocket.

**Geometry** (stations in m aft of the nose tip): tangent-ogive nose 0-0.5 (d 0.12); stage-2
cylinder 0.5-3.0 (d 0.12); flare 3.0-3.2 (0.12 -> 0.235, part of stage 1, as an interstage);
stage-1 cylinder 3.2-4.0 (d 0.235). Stage-1 fins: 4, span 0.22, chords 0.25/0.15, LE sweep
24.4 deg, root LE at 3.75 (so the tip trailing edge is flush with the base at 4.0); stage-2 fins:
4, span 0.15, chords 0.15/0.15, LE sweep 45 deg, root LE at 2.65 (tip TE at 2.95, just ahead of
the stage-2 base at 3.0). Both fin sets lie in the same two planes ("+" cruciform).

**Masses** (Table 1 and docs/reading_notes.md): stage 1 55.0 kg with 29.0 kg propellant (=
19,300 N x 2.8 s / (190 s g0)); stage 2 37.0 kg with 14.7 kg propellant (= 5,950 N x 4.6 s /
(190 s g0); Table 1's "14.7 kg without propellant" is read as the propellant mass, the reading
consistent with Isp; ``paper_rocket(stage2_reading="dry")`` flies the other reading, 14.7 kg dry
and 22.3 kg propellant, for which the stated Isp check is relaxed by giving the implied Isp).

**Mass model** (the paper gives no centres of mass or inertias; component masses and shapes
chosen to be physically plausible for a 0.12/0.235 m sounding rocket, propellant density
~1,750 kg/m^3, steel booster case, aluminium fins). Each component is a uniform solid or
thin-walled
cylinder/cone; ``paper_mass_components()`` lists them and ``tests/test_paper_rocket.py`` checks
the sums against Table 1. Stage-2 grain: tube R 0.055 m, bore 0.0352 m, L 1.50 m at 1.25-2.75
(centre 2.00), nozzle exit at 3.00. Stage-1 grain: tube R 0.1125 m, bore 0.0644 m, L 0.62 m at
3.22-3.84 (centre 3.53), nozzle exit at 4.00. ``mass_report()`` gives the centre of mass at
ignition, at each burnout and after separation (also in README.md).
"""

import math

import jax.numpy as jnp
import numpy as np

from ...components import combine, fins, point_mass, solid_cylinder, tube
from ...constants import STANDARD_GRAVITY
from ...geometry import Cylinder, FinSet, NoseCone, Transition
from ...mass import MassProperties
from ...mission import ExternalLoad, Launch, Mission, Timeline
from ...motor import SolidMotor
from ...rocket import Rocket, Stage

STAGE1_THRUST = 19_300.0
STAGE2_THRUST = 5_950.0
STAGE1_BURN_TIME = 2.8
STAGE2_BURN_TIME = 4.6
SPECIFIC_IMPULSE = 190.0
STAGE1_MASS = 55.0
STAGE1_PROPELLANT = 29.0
STAGE2_MASS = 37.0
STAGE2_PROPELLANT = 14.7
PAYLOAD_MASS = 12.0
IGNITION_DELAY = 18.0
RELEASE_TIME = 100.0
LAUNCH_ELEVATION = math.radians(85.0)
#: Reference area (stage-2 cross-section, m^2) and length (its radius, m) of Sect. 2.2.
PAPER_REFERENCE_AREA = math.pi * 0.12**2 / 4
PAPER_REFERENCE_LENGTH = 0.06


def paper_mass_components():
    """Dry-structure components of each stage: {stage name: [(part name, MassProperties)]}."""
    stage2 = [
        ("nose shell (tangent ogive, GFRP)", tube(1.0, 0.10, 0.50, 0.045)),
        ("payload and avionics", solid_cylinder(11.0, 0.50, 1.10, 0.055)),
        ("forward closure and igniter", point_mass(0.5, 1.17, 0.055)),
        ("stage-2 motor case (aluminium)", tube(5.0, 1.15, 2.85, 0.058)),
        ("stage-2 nozzle and aft closure", point_mass(1.8, 2.90, 0.045)),
        ("stage-2 fins (4, Al 4 mm) and fin can", fins(1.5, 4, 2.80, 0.06, 0.15)),
        ("stage-2 airframe tubes and couplers", tube(1.5, 1.10, 3.00, 0.059)),
    ]
    stage1 = [
        ("interstage flare", tube(3.0, 3.00, 3.20, 0.09)),
        ("forward closure", point_mass(1.5, 3.20, 0.11)),
        ("stage-1 motor case (steel)", tube(9.0, 3.20, 3.90, 0.114)),
        ("stage-1 nozzle and aft closure", point_mass(4.5, 3.93, 0.08)),
        ("stage-1 fins (4, Al 6 mm) and fin can", fins(4.0, 4, 3.87, 0.1175, 0.22)),
        ("stage-1 airframe, rail lugs, harness", tube(4.0, 3.20, 4.00, 0.116)),
    ]
    return {"stage 1": stage1, "stage 2": stage2}


def _structure(components):
    return combine([c for _, c in components])


def paper_rocket(
    cant1=0.0, cant2=0.0, stage2_reading="propellant", stage1_fin_scale=1.0
) -> Rocket:
    """The paper's rocket. ``cant1``/``cant2`` in rad. ``stage2_reading``: "propellant"
    (14.7 kg of propellant, the default) or "dry" (14.7 kg dry mass, 22.3 kg propellant).
    ``stage1_fin_scale`` scales the stage-1 fins' span and chords about their trailing edge
    (the fin-size study of Sect. 3.2.4: 0.75 and 1.25); the mass model is left unchanged."""
    if stage2_reading not in ("propellant", "dry"):
        raise ValueError(f"stage2_reading = {stage2_reading!r}; allowed: 'propellant', 'dry'")
    components = paper_mass_components()
    s1 = _structure(components["stage 1"])
    s2_components = components["stage 2"]
    stage2_propellant = STAGE2_PROPELLANT
    stage2_isp = SPECIFIC_IMPULSE
    if stage2_reading == "dry":
        stage2_propellant = STAGE2_MASS - STAGE2_PROPELLANT
        # Scale the non-payload dry parts (10.3 kg) so that the dry mass is 14.7 kg.
        factor = (STAGE2_PROPELLANT - PAYLOAD_MASS) / (
            STAGE2_MASS - STAGE2_PROPELLANT - PAYLOAD_MASS
        )
        s2_components = [
            (
                n,
                c
                if n.startswith(("payload", "nose"))
                else MassProperties(c.mass * factor, c.centre_of_mass, c.inertia * factor),
            )
            for n, c in s2_components
        ]
        stage2_isp = STAGE2_THRUST * STAGE2_BURN_TIME / (stage2_propellant * STANDARD_GRAVITY)
    s2 = _structure(s2_components)
    stage1 = Stage(
        mass=STAGE1_MASS,
        structure_centre_of_mass=s1.centre_of_mass,
        structure_inertia=s1.inertia,
        motor=SolidMotor(
            thrust=STAGE1_THRUST,
            burn_time=STAGE1_BURN_TIME,
            specific_impulse=SPECIFIC_IMPULSE,
            propellant_mass=STAGE1_PROPELLANT,
            grain_station=3.53,
            grain_length=0.62,
            grain_outer_radius=0.1125,
            grain_inner_radius=0.0644,
            nozzle_exit_station=4.0,
            nozzle_exit_diameter=0.14,
        ),
        sections=(Transition(0.2, 0.12, 0.235), Cylinder(0.8, 0.235)),
        fin_sets=(
            FinSet(
                4,
                0.22 * stage1_fin_scale,
                0.25 * stage1_fin_scale,
                0.15 * stage1_fin_scale,
                math.radians(24.4),
                4.0 - 0.25 * stage1_fin_scale,
                0.006,
            ),
        ),
        name="stage 1",
        fin_cants=[cant1],
    )
    stage2 = Stage(
        mass=float(s2.mass) + stage2_propellant,
        structure_centre_of_mass=s2.centre_of_mass,
        structure_inertia=s2.inertia,
        motor=SolidMotor(
            thrust=STAGE2_THRUST,
            burn_time=STAGE2_BURN_TIME,
            specific_impulse=stage2_isp,
            propellant_mass=stage2_propellant,
            grain_station=2.0,
            grain_length=1.5,
            grain_outer_radius=0.055,
            grain_inner_radius=0.0352 if stage2_reading == "propellant" else 0.02,
            nozzle_exit_station=3.0,
            nozzle_exit_diameter=0.08,
        ),
        sections=(NoseCone(0.5, 0.12, "tangent_ogive"), Cylinder(2.5, 0.12)),
        fin_sets=(FinSet(4, 0.15, 0.15, 0.15, math.radians(45.0), 2.65, 0.004),),
        name="stage 2",
        fin_cants=[cant2],
    )
    return Rocket((stage1, stage2))


def paper_timeline() -> Timeline:
    return Timeline(
        ignition_delays=[IGNITION_DELAY], separation_delays=[0.0], release_time=RELEASE_TIME
    )


def paper_aero():
    """The shipped aerodynamic tables of the paper rocket (full stack, stage 2 alone), built by
    ``python -m rocketjax.io.tables examples/paper.toml --out rocketjax/data --plots`` (see
    ``rocketjax/data``)."""
    from importlib import resources

    from ...aero import load_aero_table

    data = resources.files("rocketjax") / "data"
    return tuple(
        load_aero_table(data / name) for name in ("paper_full_stack.npz", "paper_stage2.npz")
    )


def paper_mission(rocket=None, aero="paper") -> Mission:
    """The paper's flight: 85 deg launch toward +x_G, 18 s coast, release at 100 s, with the
    shipped panel-method tables (``aero="paper"``), given tables, or none (``aero=None``)."""
    if isinstance(aero, str):
        if aero != "paper":
            raise ValueError(f"aero = {aero!r}; allowed: 'paper', None or a tuple of AeroTable")
        aero = paper_aero()
    return Mission(
        rocket=paper_rocket() if rocket is None else rocket,
        timeline=paper_timeline(),
        launch=Launch(elevation=LAUNCH_ELEVATION),
        aero=aero,
    )


def mass_report(rocket: Rocket) -> dict:
    """Centre of mass (station, m), mass (kg) and inertias (kg m^2) at the flight events."""
    full = [s.motor.propellant_mass for s in rocket.stages]
    events = {}

    def record(name, configuration, propellant):
        mp = rocket.mass_properties(configuration, propellant)
        events[name] = {
            "mass_kg": float(mp.mass),
            "centre_of_mass_m": float(mp.centre_of_mass),
            "inertia_xx_kg_m2": float(mp.inertia[0, 0]),
            "inertia_yy_kg_m2": float(mp.inertia[1, 1]),
        }

    propellant = list(full)
    for k in range(rocket.num_stages):
        record(f"stage {k + 1} ignition", k, propellant)
        propellant[k] = 0.0 * full[k]
        record(f"stage {k + 1} burnout", k, propellant)
        if k + 1 < rocket.num_stages:
            record(f"after stage {k + 1} separation", k + 1, propellant)
    return events


# --- The validation rocket of Sect. 2.3.2 ---------------------------------------------------

VALIDATION_MASS = 70.0
VALIDATION_PROPELLANT = 20.0
VALIDATION_BURN_TIME = 2.0
VALIDATION_THRUST = 20_000.0
VALIDATION_LATERAL_FORCE = 10.0
VALIDATION_LENGTH = 2.0
VALIDATION_RADIUS = 0.1
VALIDATION_DRY_CENTRE = 0.9
VALIDATION_GRAIN_STATION = 1.9


def validation_rocket() -> Rocket:
    """The simple rocket of Sect. 2.3.2: 70 kg, 20 kg grain at the nozzle, 2.0 s, 20 kN.

    Our choices (the paper gives none): a 2.0 m long, 0.2 m diameter body; the 50 kg dry
    structure as a uniform solid cylinder with its centre at 0.9 m; the grain small (R 0.04 m,
    L 0.1 m, solid) with its centre at the nozzle exit, 1.9 m — "small, near the nozzle", and with
    O = e the paper's jet term vanishes, as it must for the particle emulation the paper compares
    with (particles leave from the grain without relative velocity).
    """
    dry = VALIDATION_MASS - VALIDATION_PROPELLANT
    length, radius = VALIDATION_LENGTH, VALIDATION_RADIUS
    inertia = np.array([0.5 * dry * radius**2, dry * (3 * radius**2 + length**2) / 12])
    isp = VALIDATION_THRUST * VALIDATION_BURN_TIME / (VALIDATION_PROPELLANT * STANDARD_GRAVITY)
    motor = SolidMotor(
        thrust=VALIDATION_THRUST,
        burn_time=VALIDATION_BURN_TIME,
        specific_impulse=isp,
        propellant_mass=VALIDATION_PROPELLANT,
        grain_station=VALIDATION_GRAIN_STATION,
        grain_length=0.1,
        grain_outer_radius=0.04,
        grain_inner_radius=0.0,
        nozzle_exit_station=VALIDATION_GRAIN_STATION,
    )
    stage = Stage(
        mass=VALIDATION_MASS,
        structure_centre_of_mass=VALIDATION_DRY_CENTRE,
        structure_inertia=inertia,
        motor=motor,
        sections=(NoseCone(0.3, 2 * radius, "cone"), Cylinder(length - 0.3, 2 * radius)),
        name="validation",
    )
    return Rocket((stage,))


def validation_mission(lateral_force=VALIDATION_LATERAL_FORCE) -> Mission:
    """Vertical launch, no aerodynamics, a body-fixed lateral force (N, along z_b) at the
    initial centre of mass; the flight ends at burnout (2.0 s)."""
    rocket = validation_rocket()
    initial = rocket.mass_properties(0, [VALIDATION_PROPELLANT])
    return Mission(
        rocket=rocket,
        timeline=Timeline(
            ignition_delays=[0.0], separation_delays=[0.0], release_time=VALIDATION_BURN_TIME
        ),
        launch=Launch(elevation=math.pi / 2),
        aero=None,
        external_load=ExternalLoad(
            force_body=jnp.array([0.0, 0.0, lateral_force]),
            station=initial.centre_of_mass,
        ),
    )
