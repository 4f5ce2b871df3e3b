"""The paper's published numbers, for comparison (Sect. 3; Tables 2-5).

The tables are printed headed "δ1 / δ2", but (``docs/reading_notes.md``) their rows are δ2 and
their columns δ1. Here every table is stored as printed (``[row, column]``) and ``by_cant`` returns
it indexed ``[i_δ1, i_δ2]``.
"""

import numpy as np

CANT_GRID_DEG = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])

#: Table 2: maximum spin rate (rad/s) during the first-stage burn; printed rows = δ2.
TABLE2_MAX_SPIN_BURN1 = np.array(
    [
        [0.00, 5.25, 10.51, 15.77, 21.02, 26.27],
        [0.67, 4.83, 10.09, 15.35, 20.6, 25.86],
        [1.33, 4.41, 9.67, 14.93, 20.18, 25.44],
        [2.00, 3.99, 9.25, 14.51, 19.76, 25.02],
        [2.66, 3.75, 8.83, 14.09, 19.34, 24.60],
        [3.33, 4.08, 8.41, 13.67, 18.92, 24.17],
    ]
)
#: Table 3: maximum spin rate (rad/s) during the second-stage burn; printed rows = δ2.
TABLE3_MAX_SPIN_BURN2 = np.array(
    [
        [0.00, 0.00, 0.00, 0.00, 0.00, 0.00],
        [12.94, 12.94, 12.94, 12.94, 12.94, 12.94],
        [25.88, 25.87, 25.87, 25.88, 25.88, 25.88],
        [38.83, 38.81, 38.82, 38.83, 38.83, 38.83],
        [51.77, 51.75, 51.74, 51.75, 51.75, 51.76],
        [64.69, 64.7, 64.67, 64.67, 64.68, 64.68],
    ]
)
#: Table 4: normalised 95 % ellipse area; printed rows = δ2.
TABLE4_NORMALISED_AREA = np.array(
    [
        [1.00, 0.71, 0.66, 0.63, 0.55, 0.51],
        [0.98, 0.68, 0.65, 0.62, 0.54, 0.50],
        [0.97, 0.66, 0.64, 0.61, 0.54, 0.50],
        [0.96, 0.65, 0.65, 0.61, 0.54, 0.51],
        [0.94, 0.66, 0.66, 0.63, 0.55, 0.52],
        [0.91, 0.65, 0.66, 0.62, 0.54, 0.51],
    ]
)
#: Table 5: mean payload-release altitude (km); printed rows = δ2.
TABLE5_RELEASE_ALTITUDE_KM = np.array(
    [
        [47.43, 47.27, 47.25, 47.25, 47.29, 47.27],
        [47.48, 47.28, 47.27, 47.26, 47.28, 47.25],
        [47.51, 47.28, 47.26, 47.25, 47.28, 47.24],
        [47.49, 47.23, 47.24, 47.24, 47.25, 47.21],
        [47.45, 47.22, 47.22, 47.23, 47.23, 47.18],
        [47.43, 47.18, 47.19, 47.20, 47.21, 47.14],
    ]
)

NON_SPINNING_AREA_KM2 = 167.8
STAGE1_ONLY_AREA_KM2 = 165.3
STAGE2_ONLY_AREA_KM2 = 1.2
SPINNING_AREA_KM2 = 84.6  # δ1 = 0.5°, δ2 = 0.1°
RELEASE_DOWNRANGE_KM = 12.2
RELEASE_ALTITUDE_KM = 47.43
FIN_STUDY_AREA_KM2 = {"original": 86.1, "small": 226.4, "large": 46.7}  # δ1 = 0.5°, δ2 = 0
SINGLE_CASE = {"phi1_deg": 0.2, "phi2_deg": 0.3, "theta1_deg": -70.0, "theta2_deg": -50.0}
SINGLE_CASE_LATERAL_KM = {"non-spinning": 7.7, "spinning": 5.1}
SINGLE_CASE_VELOCITY_DEFLECTION_DEG = {"non-spinning": 27.0, "spinning": 21.5}
STATIC_MARGIN_M = {
    "full stack, ignition": 0.42,
    "stage-1 burnout": 0.44,
    "stage 2 after separation": 0.58,
    "stage-2 burnout": 0.74,
}


def by_cant(table):
    """A printed table re-indexed ``[i_δ1, i_δ2]``."""
    return np.asarray(table).T
