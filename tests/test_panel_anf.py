"""Army-Navy Basic Finner: panel + semi-empirical table vs DREV free-flight data.

Data: /work/shared/reference/anf_dupuis1997_table8_6dof.csv (6-DOF fits; moments about 5.5 cal;
lref = d, Sref = pi d^2/4; cx0 includes power-off base drag). Mach 1.2-3.5 (outside the
transonic band), shots with DBSQ < 0.5 deg^2 excluded from the CN_alpha / x_cp gates (README).
Range conditions for friction: 1 atm, 20 C (a = 343.2 m/s), d = 0.030 m.

Targets that the linear cruciform model does NOT meet are kept at their specified tolerance
and marked ``xfail(strict=True)`` with the measured numbers; the regression pins below them
record the model's present values.
"""

import csv
import math

import numpy as np
import pytest
import rocketjax_panel as rp
from conftest import reference_file

DATA = reference_file("anf_dupuis1997_table8_6dof.csv")
D = 0.030


def _rows():
    with open(DATA) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    out = []
    for r in rows:
        m = float(r["mach"])
        if 1.2 <= m <= 3.5:
            out.append(
                {k: (float(v) if k not in ("shot", "note") and v else v) for k, v in r.items()}
            )
    return out


@pytest.fixture(scope="module")
def anf():
    rows = _rows()
    mach = np.array(sorted({r["mach"] for r in rows}))
    tb = rp.build_table(
        rp.basic_finner(D),
        mach,
        reference_area=math.pi * D * D / 4,
        reference_length=D,
        reference_station=5.5 * D,
        panel_density=2.0,  # as the shipped tables
        progress=False,
    )
    model = {}
    xcp = rp.centre_of_pressure_station(tb) / D
    for i, m in enumerate(mach):
        q = 0.7 * 101325.0 * m * m  # gamma p M^2 / 2 at 1 atm
        model[m] = dict(
            cna=tb.c_z_alpha[i],
            xcp=xcp[i],
            clp=tb.m_x_omega[i],
            cmq=tb.m_y_omega[i],
            cx0=float(tb.friction_coefficient(m, q) + tb.c_x0_pressure[i] + tb.c_x0_base[i]),
        )
    return rows, model


def _rel(model, rows, key, mkey, dbsq_min=None):
    out = []
    for r in rows:
        if dbsq_min is not None and r["dbsq_deg2_O"] < dbsq_min:
            continue
        out.append(model[r["mach"]][mkey] / r[key] - 1.0)
    return np.array(out)


def test_centre_of_pressure_within_0p3_cal(anf):
    rows, model = anf
    err = [
        model[r["mach"]]["xcp"] - r["x_cp_cal_DERIVED"] for r in rows if r["dbsq_deg2_O"] >= 0.5
    ]
    assert np.max(np.abs(err)) < 0.3  # measured max 0.23 cal (M 1.33; 0.21 before issue 3)


def test_roll_damping_within_20pct(anf):
    rows, model = anf
    err = _rel(model, rows, "clp_per_rad_M", "clp")
    assert np.max(np.abs(err)) < 0.20  # measured: -13.6 % ... +5.6 % (before: -1 ... -18 %)


def _groups(rows):
    """Shots grouped by Mach (within 0.1): medians damp the shot-to-shot scatter (Cmq probable
    errors 1-14 %, e.g. -398 vs -254 at M 2.66/2.74)."""
    ms = sorted({r["mach"] for r in rows})
    groups, cur = [], [ms[0]]
    for m in ms[1:]:
        if m - cur[0] < 0.1:
            cur.append(m)
        else:
            groups.append(cur)
            cur = [m]
    groups.append(cur)
    return groups


def test_pitch_damping_within_25pct_of_group_median(anf):
    # model C_mq (quasi-steady, no C_m_alphadot) vs the median of C_mq + C_m_alphadot per
    # Mach group (measured medians -18 % ... +9 %); per shot some exceed 25 % (M 1.254: +32 %,
    # M 2.663: -37 %)
    rows, model = anf
    for g in _groups(rows):
        data = np.median([r["cmq_plus_cmadot_M"] for r in rows if r["mach"] in g])
        mod = np.median([model[m]["cmq"] for m in g])
        assert abs(mod / data - 1) < 0.25, (g, mod, data)


@pytest.mark.xfail(
    strict=True,
    reason="supersonic CN_alpha still low: -6.8 % (M1.80) ... -16.3 % (M1.25), -15 % (M2.36), "
    "-12.5 % (M3.31) with the doublet body + Busemann fins (was -9 % ... -26 % with the flat "
    "body image). A moment balance on the data (CP) puts the missing lift on the fins "
    "(fins + carry-over ~ +10 % at M1.8, ~ +18 % at M3 above linear theory); the second-order "
    "body rule raises CN_alpha to -5 ... -16 % but moves x_cp 0.33 cal forward (fails)",
)
def test_normal_force_slope_within_10pct(anf):
    rows, model = anf
    err = _rel(model, rows, "cn_alpha_per_rad", "cna", dbsq_min=0.5)
    assert np.max(np.abs(err)) < 0.10


def test_normal_force_slope_regression_pin(anf):
    # present values (Richardson, density 2); 2 % = tolerance for harmless numerical changes
    # (flat body image before issue 3: 10.31 and 6.72)
    _, model = anf
    assert model[1.799]["cna"] == pytest.approx(10.52, rel=0.02)
    assert model[2.969]["cna"] == pytest.approx(7.69, rel=0.02)


@pytest.mark.xfail(
    strict=True,
    reason="zero-yaw axial force is 2-13 % low (-1.9 % M2.74 ... -13.4 % M2.75): Hoerner's "
    "finless-body base pressure used without a fin-at-base increment (no documented increment "
    "in /work/shared/reference: the 40-60 % claim there is flagged unverified)",
)
def test_axial_force_within_10pct(anf):
    rows, model = anf
    err = _rel(model, rows, "cx0", "cx0")
    assert np.max(np.abs(err)) < 0.10


def test_axial_force_regression_15pct(anf):
    # regression guard, NOT the target (see the xfail above): every shot within 15 %
    rows, model = anf
    err = _rel(model, rows, "cx0", "cx0")
    assert np.max(np.abs(err)) < 0.15
