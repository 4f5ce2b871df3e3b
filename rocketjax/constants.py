"""Physical constants (SI), with their sources."""

#: Standard gravity, m/s^2 (U.S. Standard Atmosphere 1976; also the Isp convention).
STANDARD_GRAVITY = 9.80665
#: Effective Earth radius of the U.S. Standard Atmosphere 1976 (geopotential conversion), m.
EARTH_RADIUS = 6_356_766.0
#: Universal gas constant as used by the U.S. Standard Atmosphere 1976, J/(mol K).
GAS_CONSTANT_US76 = 8.31432
#: Sea-level mean molar mass of air (US76), kg/mol.
AIR_MOLAR_MASS = 0.0289644
#: Ratio of specific heats of air.
HEAT_CAPACITY_RATIO = 1.4
#: Sutherland's law constants of US76: mu = beta T^1.5 / (T + S).
SUTHERLAND_BETA = 1.458e-6
SUTHERLAND_S = 110.4
