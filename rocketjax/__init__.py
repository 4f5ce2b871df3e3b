"""rocketjax: a JAX-vectorised, differentiable 6-DOF simulator of multi-stage solid
sounding rockets.

Importing rocketjax switches JAX to 64-bit floats (``jax_enable_x64``): the dynamics are
integrated in float64 (release points of ~10^5 m need it; see ``benchmarks/RESULTS.md``).
"""

import jax

jax.config.update("jax_enable_x64", True)

from .aero import AeroTable, load_aero_table  # noqa: E402
from .atmosphere import AtmosphereState, standard_atmosphere  # noqa: E402
from .flight import Flight, SolverOptions, simulate  # noqa: E402
from .geometry import Cylinder, FinSet, NoseCone, Transition  # noqa: E402
from .gravity import gravity_acceleration  # noqa: E402
from .mass import MassProperties  # noqa: E402
from .mission import ExternalLoad, Launch, Mission, Timeline  # noqa: E402
from .motor import SolidMotor  # noqa: E402
from .rocket import Rocket, Stage  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "AeroTable",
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
    "SolverOptions",
    "Stage",
    "Timeline",
    "Transition",
    "gravity_acceleration",
    "load_aero_table",
    "simulate",
    "standard_atmosphere",
]
