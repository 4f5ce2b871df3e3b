r"""Vectorised influence kernels of Woodward constant-pressure (:math:`\Delta C_p`) panels and of
the axial line sources of the body.

Coordinates of one mean plane: ``X`` downstream (m aft of the nose tip), ``s`` lateral in the
plane, ``h`` along the plane normal. The free stream is :math:`V` along ``+X``;
:math:`\beta = \sqrt{|1 - M^2|}`. A panel carries a uniform lifting pressure
:math:`\Delta C_p = C_p(-h\ \text{side}) - C_p(+h\ \text{side})` (positive = force along ``+h``).

**In-plane normal wash** (control point in the panel's own plane). From linearised lifting-
surface theory, the normal velocity induced in the plane by a loading :math:`\Delta C_p` is

.. math::
    \frac{w}{V} = \frac{1}{8\pi}\,\mathrm{FP}\!\!\iint \Delta C_p
        \frac{1}{y_0^2}\Big(1 + \frac{x_0}{\sqrt{x_0^2 + \beta^2 y_0^2}}\Big)\,d\xi\,d\eta
    \quad (M<1),\qquad
    \frac{w}{V} = \frac{1}{4\pi}\,\mathrm{FP}\!\!\iint_{x_0>\beta|y_0|} \Delta C_p
        \frac{x_0}{y_0^2\sqrt{x_0^2-\beta^2 y_0^2}}\,d\xi\,d\eta \quad (M>1),

:math:`x_0 = X - \xi`, :math:`y_0 = s - \eta` (Hadamard finite part at :math:`y_0 = 0`; the
constants :math:`1/8\pi`, :math:`1/4\pi` are Woodward's). For a constant-pressure trapezoid the
chordwise integral is elementary (:math:`\int(1+x_0/R)\,dx_0 = x_0 + R`,
:math:`\int x_0/R\,dx_0 = R`), which leaves one spanwise integral per straight edge of the form
:math:`\mathrm{FP}\int \sqrt{A s^2 + 2Bs + C}/s^2\,ds` (plus a rational part subsonically).
Its closed-form antiderivative (``_G_sub``/``_G_sup``) evaluated at the ends of the interval gives
the finite part exactly (the :math:`-1/s` and :math:`\ln|s|` terms of the antiderivative are the
Hadamard/Cauchy prescriptions). Supersonically the interval is clipped to the forward Mach cone
of the control point and the influence is zero outside it. The sign check is 2-D flow: a strip
gives :math:`w/V = \Delta C_p \ln((c-x)/x)/(4\pi)` (thin-airfoil theory) subsonically and
:math:`w/V = -\beta\Delta C_p/4` (Ackeret) supersonically.

**Cross-plane wash** (control point in the *other* mean plane). The needed component is the
velocity along the panel's own span direction ``s``. With :math:`\mu = \Delta\phi` the doublet
strength, :math:`v_s = \iint (\partial\mu/\partial\eta)\,D\,d\xi d\eta`, and since
:math:`\partial\mu/\partial\xi = \tfrac{V}{2}\Delta C_p` on the panel, :math:`v_s` is a line
integral around the panel perimeter (counter-clockwise in :math:`(\xi,\eta)`) of the potential
of a semi-infinite streamwise doublet line,

.. math::
    \frac{v_s}{V} = \frac{\Delta C_p}{2}\oint \frac{h}{2\pi\rho^2} f(x_0,\rho)\,d\xi,\quad
    f = \tfrac12\Big(1 + \frac{x_0}{\sqrt{x_0^2+\beta^2\rho^2}}\Big)\ (M<1),\quad
    f = \frac{x_0}{\sqrt{x_0^2-\beta^2\rho^2}}\ \text{in the Mach cone}\ (M>1),

:math:`\rho^2 = (s-\eta)^2 + h^2`. This is exact linear theory (only the streamwise vorticity of
the sheet induces a velocity along ``s``). The streamwise side edges integrate in closed form;
the swept leading/trailing edges by Gauss-Legendre quadrature (supersonically after the
substitution :math:`\eta = \bar\eta + \tfrac12\Delta\eta\sin\theta` on the part inside the Mach
cone, which removes the inverse-square-root end singularities).

**Body thickness**: axial line sources of slender-body strength :math:`q = V\,dA/dX`,
piecewise linear, giving :math:`u` in closed form (``line_source_u``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["inplane_wash", "crossplane_wash", "horseshoe_wash", "line_source_u"]

_TINY = 1e-300


def _log_w_plus_sqrtP(w, sqrtP, bs2):
    """ln|w + sqrtP| with sqrtP^2 = w^2 +- bs2 (bs2 = beta^2 s^2), cancellation-free."""
    pos = w >= 0.0
    a = np.where(pos, w + sqrtP, 1.0)
    b = np.where(pos, 1.0, np.maximum(sqrtP - w, _TINY))
    return np.where(pos, np.log(np.maximum(a, _TINY)), np.log(np.maximum(bs2, _TINY)) - np.log(b))


def _G_sub(a, m, s, beta):
    """Antiderivative in s of [x0 + sqrt(x0^2 + beta^2 s^2)]/s^2 with x0 = a + m s (M<1),
    up to an additive constant that depends on (a, m) only."""
    A = m * m + beta * beta
    B = a * m
    x0 = a + m * s
    sqrtP = np.sqrt(x0 * x0 + (beta * s) ** 2)
    sgn = np.where(a >= 0.0, 1.0, -1.0)
    w = sgn * x0  # = |a| + sign(a) m s
    bs2 = (beta * s) ** 2
    logs = np.log(np.maximum(np.abs(s), _TINY))
    rA = np.sqrt(A)
    y = A * s + B
    x = rA * sqrtP
    ba2 = (beta * a) ** 2
    logI1 = np.where(
        y >= 0.0,
        np.log(np.maximum(x + y, _TINY)),
        np.log(np.maximum(ba2, _TINY)) - np.log(np.maximum(x - y, _TINY)),
    )
    return (
        -(a + sqrtP) / s
        + m * logs
        + rA * logI1
        - sgn * m * (_log_w_plus_sqrtP(w, sqrtP, bs2) - logs)
    )


def _G_sup(a, m, s, beta):
    """Antiderivative in s of sqrt((a + m s)^2 - beta^2 s^2)/s^2 (M>1) on the part of the line
    inside the Mach cone (where the radicand is >= 0 and a + m s > 0)."""
    A = m * m - beta * beta
    B = a * m
    x0 = a + m * s
    P = np.maximum(x0 * x0 - (beta * s) ** 2, 0.0)
    sqrtP = np.sqrt(P)
    sgn = np.where(a >= 0.0, 1.0, -1.0)
    w = sgn * x0
    bs2 = (beta * s) ** 2
    logs = np.log(np.maximum(np.abs(s), _TINY))
    y = A * s + B
    absa = np.maximum(np.abs(a), _TINY)
    # A * I1
    neg = A < 0.0
    rnA = np.sqrt(np.abs(A))
    t_asin = rnA * np.arcsin(np.clip(y / (absa * beta), -1.0, 1.0))
    x = rnA * sqrtP
    logI1 = np.where(
        y >= 0.0,
        np.log(np.maximum(x + y, _TINY)),
        np.log(np.maximum((beta * a) ** 2, _TINY)) - np.log(np.maximum(np.abs(y) + x, _TINY)),
    )
    t_log = rnA * logI1
    AI1 = np.where(neg, t_asin, t_log)
    AI1 = np.where(np.abs(A) < 1e-12, 0.0, AI1)
    return -sqrtP / s + AI1 - sgn * m * (_log_w_plus_sqrtP(w, sqrtP, bs2) - logs)


def _nudge(s, scale):
    """Keep interval ends off s = 0 (a control point on the extension of a side edge)."""
    tol = 1e-9 * scale
    return np.where(np.abs(s) < tol, np.where(s >= 0, tol, -tol), s)


def _edge_fp(xp, sp, e1, e2, x1, x2, beta, supersonic, scale):
    """FP spanwise integral for one straight edge x = x1 + m (eta - e1), eta in [e1, e2]."""
    m = (x2 - x1) / (e2 - e1)
    a = xp - (x1 + m * (sp - e1))  # edge extended to the control point's span station
    a = np.where(np.abs(a) < 1e-9 * scale, 1e-9 * scale, a)
    s_lo = sp - e2
    s_hi = sp - e1
    if not supersonic:
        lo, hi = _nudge(s_lo, scale), _nudge(s_hi, scale)
        return _G_sub(a, m, hi, beta) - _G_sub(a, m, lo, beta)
    # valid set {a + m s > beta |s|}: an interval [L, U] (concave constraint)
    inf = np.inf
    pos = a > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        U_pos = np.where(m - beta < 0.0, a / (beta - m), inf)
        L_pos = np.where(m + beta > 0.0, -a / (m + beta), -inf)
        # a <= 0: only one side can be valid
        L_neg = np.where(m > beta, -a / (m - beta), np.where(m < -beta, -inf, inf))
        U_neg = np.where(m > beta, inf, np.where(m < -beta, -a / (m + beta), -inf))
    L = np.where(pos, L_pos, L_neg)
    U = np.where(pos, U_pos, U_neg)
    L = np.maximum(L, s_lo)
    U = np.minimum(U, s_hi)
    ok = U > L
    L = np.where(ok, L, -1.0)
    U = np.where(ok, U, 1.0)
    L, U = _nudge(L, scale), _nudge(U, scale)
    val = _G_sup(a, m, U, beta) - _G_sup(a, m, L, beta)
    return np.where(ok, val, 0.0)


def inplane_wash(xp, sp, mesh, mach, chunk=200000):
    r"""Normal wash :math:`w/V` at in-plane points per unit :math:`\Delta C_p` of each panel.

    **Arguments:** ``xp, sp`` (n_i,) receiving points (m, plane coordinates); ``mesh`` a
    :class:`PanelMesh`; ``mach`` free-stream Mach number (not 1).

    **Returns:** (n_i, n_j) array; positive = along the plane normal ``+h``.
    """
    supersonic = mach > 1.0
    beta = np.sqrt(abs(1.0 - mach * mach))
    scale = float(np.max(np.abs(mesh.xte1)) + 1.0)
    ni, nj = xp.size, mesh.n
    out = np.empty((ni, nj))
    rows = max(1, chunk // nj)
    for i0 in range(0, ni, rows):
        sl = slice(i0, min(ni, i0 + rows))
        X = xp[sl, None]
        S = sp[sl, None]
        g_le = _edge_fp(X, S, mesh.eta1, mesh.eta2, mesh.xle1, mesh.xle2, beta, supersonic, scale)
        g_te = _edge_fp(X, S, mesh.eta1, mesh.eta2, mesh.xte1, mesh.xte2, beta, supersonic, scale)
        k = 1.0 / (4.0 * np.pi) if supersonic else 1.0 / (8.0 * np.pi)
        out[sl] = k * (g_le - g_te)
    return out


_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


def _f_axial_sub(x0, rho, beta):
    return 0.5 * (1.0 + x0 / np.sqrt(x0 * x0 + (beta * rho) ** 2))


def _side_sub(xp, xa, xb, rho, beta):
    """int_{xa}^{xb} f_sub(xp - xi) dxi."""

    def T(x0):
        return x0 + np.sqrt(x0 * x0 + (beta * rho) ** 2)

    return 0.5 * (T(xp - xa) - T(xp - xb))


def _side_sup(xp, xa, xb, rho, beta):
    def S(x0):
        return np.where(x0 > 0.0, np.sqrt(np.maximum(x0 * x0 - (beta * rho) ** 2, 0.0)), 0.0)

    return S(xp - xa) - S(xp - xb)


def _swept_sub(xp, sp, hp, e1, e2, x1, x2, beta):
    """int_{e1}^{e2} h/(2 pi rho^2) f_sub(xp - x_e(eta)) m d eta (Gauss-Legendre)."""
    m = (x2 - x1) / (e2 - e1)
    half = 0.5 * (e2 - e1)
    mid = 0.5 * (e1 + e2)
    tot = 0.0
    for xg, wg in zip(_GL_X, _GL_W, strict=True):
        eta = mid + half * xg
        x0 = xp - (x1 + m * (eta - e1))
        rho2 = (sp - eta) ** 2 + hp * hp
        tot = tot + wg * hp / (2 * np.pi * rho2) * _f_axial_sub(x0, np.sqrt(rho2), beta)
    return tot * half * m


def _swept_sup(xp, sp, hp, e1, e2, x1, x2, beta):
    """Same, supersonic: only the part of the edge inside the forward Mach cone of the point."""
    m = (x2 - x1) / (e2 - e1)
    c0 = xp - x1 + m * e1  # x0(eta) = c0 - m eta
    b2 = beta * beta
    qa = m * m - b2
    qb = 2.0 * (b2 * sp - c0 * m)
    qc = c0 * c0 - b2 * (sp * sp + hp * hp)
    disc = qb * qb - 4.0 * qa * qc
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(np.abs(qa) > 1e-14, (-qb - np.sign(qa) * sq) / (2.0 * qa), -np.inf)
        r2 = np.where(np.abs(qa) > 1e-14, (-qb + np.sign(qa) * sq) / (2.0 * qa), np.inf)
        lin_root = np.where(np.abs(qb) > 0, -qc / qb, 0.0)
    lo = np.full(np.broadcast(xp, e1).shape, -np.inf)
    hi = np.full_like(lo, np.inf)
    sub_edge = qa < -1e-14
    sup_edge = qa > 1e-14
    lin = ~(sub_edge | sup_edge)
    # qa < 0: between roots (r1 < r2); qa > 0: outside, on the branch where x0 > 0
    lo = np.where(sub_edge, r1, lo)
    hi = np.where(sub_edge, r2, hi)
    hi = np.where(sup_edge & (m > 0), r1, hi)
    lo = np.where(sup_edge & (m <= 0), r2, lo)
    hi = np.where(lin & (qb < 0), lin_root, hi)
    lo = np.where(lin & (qb >= 0), lin_root, lo)
    valid_disc = np.where(sub_edge, disc > 0.0, True)
    lo = np.maximum(lo, e1)
    hi = np.minimum(hi, e2)
    ok = valid_disc & (hi > lo)
    midp = 0.5 * (lo + hi)
    ok = ok & (c0 - m * np.where(ok, midp, 0.0) > 0.0)
    lo = np.where(ok, lo, e1)
    hi = np.where(ok, hi, e2)
    half = 0.5 * (hi - lo)
    mid = 0.5 * (hi + lo)
    tot = 0.0
    for xg, wg in zip(_GL_X, _GL_W, strict=True):
        th = 0.5 * np.pi * xg
        eta = mid + half * np.sin(th)
        x0 = c0 - m * eta
        rho2 = (sp - eta) ** 2 + hp * hp
        rad = x0 * x0 - b2 * rho2
        f = np.where((rad > 0) & (x0 > 0), x0 / np.sqrt(np.maximum(rad, _TINY)), 0.0)
        tot = tot + wg * 0.5 * np.pi * np.cos(th) * hp / (2 * np.pi * rho2) * f
    return np.where(ok, tot * half * m, 0.0)


def crossplane_wash(xp, sp, hp, mesh, mach, chunk=100000):
    r"""Velocity :math:`v_s/V` along the panel plane's span direction at points off the plane,
    per unit :math:`\Delta C_p` of each panel.

    **Arguments:** ``xp, sp, hp`` (n_i,) receiving points in the panel plane's coordinates
    (m; ``hp`` must not be 0); ``mesh``; ``mach``.

    **Returns:** (n_i, n_j) array.
    """
    supersonic = mach > 1.0
    beta = np.sqrt(abs(1.0 - mach * mach))
    side = _side_sup if supersonic else _side_sub
    swept = _swept_sup if supersonic else _swept_sub
    ni, nj = xp.size, mesh.n
    out = np.empty((ni, nj))
    rows = max(1, chunk // nj)
    sweep_le = np.abs(mesh.xle2 - mesh.xle1) > 1e-12
    sweep_te = np.abs(mesh.xte2 - mesh.xte1) > 1e-12
    for i0 in range(0, ni, rows):
        sl = slice(i0, min(ni, i0 + rows))
        X, S, H = xp[sl, None], sp[sl, None], hp[sl, None]
        r1 = (S - mesh.eta1) ** 2 + H * H
        r2 = (S - mesh.eta2) ** 2 + H * H
        tot = H / (2 * np.pi * r1) * side(X, mesh.xle1, mesh.xte1, np.sqrt(r1), beta)
        tot = tot - H / (2 * np.pi * r2) * side(X, mesh.xle2, mesh.xte2, np.sqrt(r2), beta)
        if np.any(sweep_te):
            j = np.nonzero(sweep_te)[0]
            tot[:, j] += swept(
                X, S, H, mesh.eta1[j], mesh.eta2[j], mesh.xte1[j], mesh.xte2[j], beta
            )
        if np.any(sweep_le):
            j = np.nonzero(sweep_le)[0]
            tot[:, j] -= swept(
                X, S, H, mesh.eta1[j], mesh.eta2[j], mesh.xle1[j], mesh.xle2[j], beta
            )
        out[sl] = 0.5 * tot
    return out


def line_source_u(x, r, xi, qprime, mach):
    r"""Axial perturbation velocity :math:`u/V` at points ``(x, r)`` (m) of a line source on the
    axis whose strength per unit length :math:`q(\xi)/V` is piecewise linear on the nodes ``xi``
    (m) with slopes ``qprime`` (per segment, dimensionless :math:`d(q/V)/d\xi`) and
    :math:`q = 0` at both ends.

    Subsonic: :math:`u/V = -\frac{1}{4\pi}\int q'/\sqrt{(x-\xi)^2+\beta^2r^2}\,d\xi`;
    supersonic: :math:`u/V = -\frac{1}{2\pi}\int_{\xi < x-\beta r} q'/\sqrt{(x-\xi)^2-\beta^2r^2}
    \,d\xi` (both from integrating the source potential by parts).
    """
    beta = np.sqrt(abs(1.0 - mach * mach))
    x = np.asarray(x, float)[:, None]
    r = np.asarray(r, float)[:, None]
    a, b = xi[None, :-1], xi[None, 1:]
    br = np.maximum(beta * r, 1e-12)
    if mach < 1.0:
        F = np.arcsinh((x - a) / br) - np.arcsinh((x - b) / br)
        return -(1.0 / (4 * np.pi)) * np.sum(qprime[None, :] * F, axis=1)

    def acosh_clip(t):
        return np.arccosh(np.maximum(t, 1.0))

    F = acosh_clip((x - a) / br) - acosh_clip((x - b) / br)
    return -(1.0 / (2 * np.pi)) * np.sum(qprime[None, :] * F, axis=1)


def _seg(P, A, B):
    """Biot-Savart velocity per unit circulation of the finite segment A->B at points P
    (incompressible; arrays (..., 3)); zero inside a tiny core."""
    r1 = P - A
    r2 = P - B
    r0 = B - A
    c = np.cross(r1, r2)
    c2 = np.sum(c * c, axis=-1)
    n1 = np.linalg.norm(r1, axis=-1)
    n2 = np.linalg.norm(r2, axis=-1)
    core = 1e-12 * (np.sum(r0 * r0, axis=-1) + 1e-30)
    k = np.sum(r0 * (r1 / n1[..., None] - r2 / n2[..., None]), axis=-1)
    k = np.where(c2 > core, k / (4 * np.pi * np.maximum(c2, core)), 0.0)
    return c * k[..., None]


def _semi(P, A, e):
    """Velocity per unit circulation of the semi-infinite vortex from A along unit vector e
    (to infinity) at points P."""
    r1 = P - A
    c = np.cross(e, r1)
    c2 = np.sum(c * c, axis=-1)
    n1 = np.linalg.norm(r1, axis=-1)
    cos1 = np.sum(e * r1, axis=-1) / np.maximum(n1, 1e-300)
    k = np.where(c2 > 1e-24, (1.0 + cos1) / (4 * np.pi * np.maximum(c2, 1e-300)), 0.0)
    return c * np.sqrt(c2)[..., None] * (k / np.sqrt(np.maximum(c2, 1e-300)))[..., None]


def horseshoe_wash(P, direction, mesh, mach, chunk=60000):
    r"""Subsonic vortex-lattice equivalent of the constant-pressure panels.

    Each panel's load is carried by one horseshoe vortex (bound leg on the panel's quarter-chord
    line, trailing legs along ``+X`` from its ends), the classical lumped-vortex equivalent of
    a constant-pressure panel; Prandtl-Glauert/Goethert: the geometry is solved in the
    incompressible space :math:`\tilde X = X/\beta`, where circulation and the lateral velocity
    components are unchanged. Unit :math:`\Delta C_p` on panel ``j`` (force :math:`q A_j` along
    ``+Z``) is the circulation :math:`\Gamma_j = V \Delta C_p A_j / (2\Delta\eta_j)`
    (Kutta-Joukowski).

    **Arguments:** ``P`` (n_i, 3) points ``(X, Y, Z)`` in the right-handed frame of the mesh
    plane (``Y`` = plane coordinate ``s``, ``Z`` = its normal); ``direction`` (3,) unit vector
    of the wanted velocity component; ``mesh``; ``mach < 1``.

    **Returns:** (n_i, n_j) array of :math:`v\cdot\hat d / V` per unit :math:`\Delta C_p`.
    """
    beta = np.sqrt(1.0 - mach * mach)
    c1 = mesh.xte1 - mesh.xle1
    c2 = mesh.xte2 - mesh.xle2
    z = np.zeros(mesh.n)
    A = np.stack([(mesh.xle1 + 0.25 * c1) / beta, mesh.eta1, z], axis=-1)
    B = np.stack([(mesh.xle2 + 0.25 * c2) / beta, mesh.eta2, z], axis=-1)
    e = np.array([1.0, 0.0, 0.0])
    gam = mesh.area / (2.0 * (mesh.eta2 - mesh.eta1))
    Ps = np.array(P, float).copy()
    Ps[:, 0] /= beta
    d = np.asarray(direction, float)
    ni = Ps.shape[0]
    out = np.empty((ni, mesh.n))
    rows = max(1, chunk // mesh.n)
    for i0 in range(0, ni, rows):
        sl = slice(i0, min(ni, i0 + rows))
        Q = Ps[sl, None, :]
        v = _seg(Q, A[None], B[None]) + _semi(Q, B[None], e) - _semi(Q, A[None], e)
        out[sl] = (v @ d) * gam[None, :]
    return out
