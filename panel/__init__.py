"""rocketjax_panel: numpy-only aerodynamics for finned bodies of revolution (never imports jax).

Woodward constant-pressure panels on the two mean planes of a cruciform (the paper's Fig. 3
"equivalent cruciform model"), axial line sources for body thickness, and semi-empirical
friction and base drag, producing Mach tables for the rocketjax dynamics.
"""

__version__ = "0.1.0"

from . import drag as drag
from .examples import basic_finner, paper_full_stack, paper_stage2
from .geometry import Configuration, Cylinder, FinSet, NoseCone, Transition, build_mesh
from .solve import PanelSolution, solve_mach
from .tables import (
    AeroTableData,
    build_table,
    centre_of_pressure_station,
    load_table,
    plot_tables,
    save_table,
)

__all__ = [
    "__version__",
    "AeroTableData",
    "Configuration",
    "Cylinder",
    "FinSet",
    "NoseCone",
    "PanelSolution",
    "Transition",
    "basic_finner",
    "build_mesh",
    "build_table",
    "centre_of_pressure_station",
    "load_table",
    "paper_full_stack",
    "paper_stage2",
    "plot_tables",
    "save_table",
    "solve_mach",
]
