"""Jet damping of a spinning, nutating rocket burning in vacuum, against a closed form.

Derivation (the model of ``rocketjax.dynamics``, i.e. the paper's Eqs. 16 and 19). A single-stage
axisymmetric rocket with all centres on the axis: dry mass m_d at station s_d, grain (centre O at
s_O, radial burn) and nozzle exit at s_e; thrust along the axis. About the current centre of mass
c the only moment is the jet term -2 ṁ r_Oc × (ω × r_Oe). With r_Oc = a x_b, r_Oe = b x_b,
a = s_O - s_c = m_d D / m (D = s_O - s_d), b = s_O - s_e, and I = diag(A, B, B):

    A ṗ = 0                            -> the spin p is constant;
    ẇ = (i λ - κ) w,  w = q + i r,     λ = (A - B) p / B,  κ = 2 ṁ a b / B,

so w(t) = w0 exp(i Λ(t) - K(t)) with Λ = ∫ λ dt, K = ∫ κ dt. With m = m_d + m_p decreasing at
the constant rate ṁ (dt = dm / ṁ), B m and A m are cubic polynomials in m:

    B(m) = I_d,yy + I_g,yy(m_p) + m_d D^2 m_p / m,     A(m) = I_d,xx + I_g,xx(m_p),
    I_g,xx = m_p (2R^2 - c m_p) / 2,  I_g,yy = m_p (3 (2R^2 - c m_p) + L^2) / 12,
    c = (R^2 - r0^2) / m_p0 (radial burn of a tube R, r0, L),

    K(m) = ∫_{m0}^{m} 2 b m_d D / P(x) dx,  Λ(m) = (p / ṁ) ∫_{m0}^{m} (Q(x) / P(x) - 1) dx,
    P = B m, Q = A m,

and both integrals are sums of logarithms over the roots of P (partial fractions), below.
"""

import jax
import numpy as np
import pytest

import rocketjax as rj
from rocketjax.constants import STANDARD_GRAVITY

DRY, DRY_STATION, GRAIN, GRAIN_STATION, EXIT_STATION = 50.0, 0.9, 20.0, 1.5, 2.0
R, R0, L = 0.08, 0.03, 0.6
DRY_IXX, DRY_IYY = 0.25, 16.8
THRUST, BURN = 20_000.0, 2.0
SPIN, OMEGA_Y0 = 20.0, 0.5


def jet_mission():
    motor = rj.SolidMotor(
        thrust=THRUST,
        burn_time=BURN,
        specific_impulse=THRUST * BURN / (GRAIN * STANDARD_GRAVITY),
        propellant_mass=GRAIN,
        grain_station=GRAIN_STATION,
        grain_length=L,
        grain_outer_radius=R,
        grain_inner_radius=R0,
        nozzle_exit_station=EXIT_STATION,
    )
    stage = rj.Stage(
        mass=DRY + GRAIN,
        structure_centre_of_mass=DRY_STATION,
        structure_inertia=[DRY_IXX, DRY_IYY],
        motor=motor,
        sections=(rj.NoseCone(0.3, 0.2, "cone"), rj.Cylinder(1.7, 0.2)),
    )
    return rj.Mission(
        rocket=rj.Rocket((stage,)),
        timeline=rj.Timeline([0.0], [0.0], BURN),
        launch=rj.Launch(1.2, initial_body_rates=[SPIN, OMEGA_Y0, 0.0]),
    )


def _log_sum(numerator, denominator, m, m0):
    """∫_{m0}^{m} N(x)/P(x) dx for deg N < deg P with distinct roots (partial fractions)."""
    roots = denominator.roots
    derivative = denominator.deriv()
    total = 0.0
    for root in roots:
        total = total + numerator(root) / derivative(root) * (
            np.log(m - root + 0j) - np.log(m0 - root + 0j)
        )
    return np.real(total)


def closed_form(t):
    mdot = -GRAIN / BURN
    m0 = DRY + GRAIN
    m = m0 + mdot * t
    d = GRAIN_STATION - DRY_STATION
    b = GRAIN_STATION - EXIT_STATION
    c = (R**2 - R0**2) / GRAIN
    x = np.poly1d([1.0, 0.0])
    mp = x - DRY
    grain_ixx = mp * (2 * R**2 - c * mp) / 2
    grain_iyy = mp * (3 * (2 * R**2 - c * mp) + L**2) / 12
    p_poly = (DRY_IYY + grain_iyy) * x + DRY * d**2 * mp  # P = B m
    q_poly = (DRY_IXX + grain_ixx) * x  # Q = A m
    quotient, remainder = np.polydiv(q_poly.coeffs, p_poly.coeffs)
    quotient, remainder = np.poly1d(quotient), np.poly1d(remainder)
    big_k = _log_sum(np.poly1d([2 * b * DRY * d]), p_poly, m, m0)
    integral_q_over_p = quotient(0.0) * (m - m0) + _log_sum(remainder, p_poly, m, m0)
    big_lambda = SPIN / mdot * (integral_q_over_p - (m - m0))
    w = OMEGA_Y0 * np.exp(1j * big_lambda - big_k)
    return np.real(w), np.imag(w), big_k


@pytest.fixture(scope="module")
def flight():
    ts = np.linspace(0.0, BURN, 81)
    options = rj.SolverOptions(rtol=1e-12, atol=1e-12)
    return ts, jax.jit(lambda mission: rj.simulate(mission, ts, options))(jet_mission())


def test_jet_damping_matches_closed_form(flight):
    ts, result = flight
    result.check()
    omega = np.asarray(result.omega_b)[: ts.size]
    q_ref, r_ref, big_k = closed_form(ts)
    assert big_k[-1] > 0.2  # the damping is substantial (amplitude falls by > 18 %)
    np.testing.assert_allclose(omega[:, 0], SPIN, rtol=1e-10)  # spin unchanged
    # rtol 1e-12 integration vs exact: 1e-8 rad/s is ~1e-8 of the 0.5 rad/s transverse rate.
    np.testing.assert_allclose(omega[:, 1], q_ref, atol=1e-8)
    np.testing.assert_allclose(omega[:, 2], r_ref, atol=1e-8)
    amplitude = np.hypot(omega[:, 1], omega[:, 2])
    np.testing.assert_allclose(amplitude, OMEGA_Y0 * np.exp(-big_k), rtol=1e-8)
