"""Reading and writing rocketjax data: rocket files (TOML) and the aerodynamic-table cache."""

from ._keys import RocketFileError
from .rocketfile import AeroSpec, RocketFile, load_rocket_file, read_rocket_file
from .uncertainty import load_uncertainty_file
from .writer import dump_rocket_file

__all__ = [
    "AeroSpec",
    "RocketFile",
    "RocketFileError",
    "dump_rocket_file",
    "load_rocket_file",
    "load_uncertainty_file",
    "read_rocket_file",
]
