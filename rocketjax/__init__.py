"""rocketjax: a JAX-vectorised, differentiable 6-DOF simulator of multi-stage solid
sounding rockets.

Importing rocketjax switches JAX to 64-bit floats (``jax_enable_x64``): the dynamics are
integrated in float64 (release points of ~10^5 m need it; see ``benchmarks/RESULTS.md``).
"""

import jax

jax.config.update("jax_enable_x64", True)

from .aero import AeroTable, load_aero_table  # noqa: E402
from .atmosphere import AtmosphereState, standard_atmosphere  # noqa: E402
from .environment import (  # noqa: E402
    ConstantWind,
    Environment,
    PowerLawWind,
    Site,
    StandardAtmosphere,
    TableAtmosphere,
    TableWind,
)
from .flight import Flight, SolverOptions, simulate  # noqa: E402
from .geometry import Cylinder, FinSet, NoseCone, Transition  # noqa: E402
from .gravity import gravity_acceleration  # noqa: E402
from .mass import MassProperties  # noqa: E402
from .mission import ExternalLoad, Launch, Mission, Timeline  # noqa: E402
from .montecarlo.batch import BatchOptions, BatchResults, cant_grid, run_batch  # noqa: E402
from .montecarlo.distributions import (  # noqa: E402
    Normal,
    ThrustMisalignment,
    TruncatedNormal,
    Uniform,
)
from .montecarlo.outputs import (  # noqa: E402
    Apogee,
    Impact,
    MaxAngleOfAttack,
    MaxDynamicPressure,
    MaxSpin,
    Release,
)
from .montecarlo.uncertainty import Assignments, Source, Uncertainty  # noqa: E402
from .motor import SolidMotor, TabulatedMotor  # noqa: E402
from .rocket import Rocket, Stage  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "AeroTable",
    "Apogee",
    "Assignments",
    "Impact",
    "BatchOptions",
    "BatchResults",
    "MaxAngleOfAttack",
    "MaxDynamicPressure",
    "MaxSpin",
    "Normal",
    "Release",
    "Source",
    "ThrustMisalignment",
    "TruncatedNormal",
    "Uncertainty",
    "Uniform",
    "cant_grid",
    "run_batch",
    "AtmosphereState",
    "Cylinder",
    "ExternalLoad",
    "FinSet",
    "Flight",
    "Launch",
    "MassProperties",
    "Mission",
    "NoseCone",
    "Rocket",
    "SolidMotor",
    "TabulatedMotor",
    "ConstantWind",
    "Environment",
    "PowerLawWind",
    "Site",
    "StandardAtmosphere",
    "TableAtmosphere",
    "TableWind",
    "SolverOptions",
    "Stage",
    "Timeline",
    "Transition",
    "gravity_acceleration",
    "load_aero_table",
    "simulate",
    "standard_atmosphere",
]
