r"""Assemble and solve the cruciform panel problem at one Mach number; stability derivatives.

The two mean planes carry identical meshes (horizontal: ``s = Y``, normal ``+Z``; vertical:
``s = Z``, normal ``+Y``). With :math:`A` the in-plane and :math:`C` the cross-plane influence
blocks (the reflection ``Y <-> Z`` maps one plane onto the other, so both off-diagonal blocks are
equal), the full tangency system is :math:`[[A, C], [C, A]]`. Problems symmetric in pitch
(angle of attack, pitch rate) load only the horizontal plane (:math:`C\Delta C_p^h = 0` by the
left/right symmetry) and reduce to :math:`A\Delta C_p^h = b`; the roll problems (roll rate, fin
cant) are antisymmetric under the reflection (:math:`\Delta C_p^v = -\Delta C_p^h` mapped) and
reduce to :math:`(A - C)\Delta C_p^h = b`. Fin-fin, fin-body and fin-set/fin-set interference,
including the cross-plane sidewash of the vertical fins on the horizontal ones, is therefore
all in the solved system.

Boundary conditions (normal wash :math:`w/V` the singularities must induce at each control
point, panel-plane frame ``X`` aft, ``s`` lateral, ``h`` = plane normal):

* angle of attack :math:`\alpha` (rad; nose up, the free stream arrives from ``-Z``):
  :math:`-1` on every panel (body and fins);
* pitch rate, per :math:`q^* = q\,l_{ref}/(2V)`, nose up positive about ``reference_station``:
  :math:`-2(X_c - X_{ref})/l_{ref}` on every panel;
* roll rate, per :math:`p^* = p\,l_{ref}/(2V)` about ``+X``: :math:`+2 s_c/l_{ref}` on the fin
  panels, 0 on the body panels (a spinning circular body does not move its surface normally,
  so its flat-plate image carries only the load induced by the fins);
* cant of fin set ``k`` (rad), the sense that makes that fin set alone roll positively:
  :math:`-\mathrm{sign}(s_c)` on its fin panels, 0 elsewhere.

Loads: panel ``j`` carries :math:`\Delta C_p^j q A_j` along its plane normal, applied at the
area centroid (supersonic constant-pressure panel) or at the quarter-chord point (subsonic
vortex-lattice equivalent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import PanelMesh
from .singularities import crossplane_wash, horseshoe_wash, inplane_wash

__all__ = ["PanelSolution", "solve_mach"]


@dataclass
class PanelSolution:
    """Coefficients of one Mach number, on ``reference_area``/``reference_length``.

    ``c_n_alpha``, ``c_m_alpha`` (per rad), ``c_n_q``, ``c_m_q`` (per q*), ``c_l_p`` (per p*),
    ``c_l_delta`` (n_finsets,) per rad, ``c_xi_delta`` (n_finsets,) per rad^2, plus the loads
    ``dcp_alpha`` of the alpha problem (horizontal plane) for inspection.
    """

    mach: float
    c_n_alpha: float
    c_m_alpha: float
    c_n_q: float
    c_m_q: float
    c_l_p: float
    c_l_delta: np.ndarray
    c_xi_delta: np.ndarray
    dcp_alpha: np.ndarray


def solve_mach(
    mesh: PanelMesh,
    mach: float,
    *,
    n_finsets: int,
    reference_area: float,
    reference_length: float,
    reference_station: float,
    load_factor: np.ndarray | None = None,
    rhs_sym: np.ndarray | None = None,
) -> PanelSolution:
    """Solve the five tangency problems (alpha, q*, p*, each fin-set cant) at ``mach``.

    ``mach`` must be outside the transonic band where linear theory fails (the tables blend
    across 0.85-1.2); the subsonic branch is used for ``mach < 1``. ``load_factor`` (n_panels,)
    optionally multiplies each panel's solved lifting pressure in the loads (a pressure rule
    applied after the linear tangency solution, e.g. :func:`.fin_second_order.load_factor`).
    ``rhs_sym`` (n_panels, 2) optionally replaces the normal wash of the (alpha, q*) problems
    at the control points (used by :mod:`.buildup` for the supersonic body of revolution).
    """
    if abs(mach - 1.0) < 0.05:
        raise ValueError("linear panel theory is not valid at Mach ~ 1")
    S, L, Xr = reference_area, reference_length, reference_station
    if mach < 1.0:
        xc, sc, xl, sl = mesh.vlm_points()
        z = np.zeros_like(xc)
        A = horseshoe_wash(np.stack([xc, sc, z], -1), [0.0, 0.0, 1.0], mesh, mach)
        C = horseshoe_wash(np.stack([xc, z, sc], -1), [0.0, 1.0, 0.0], mesh, mach)
    else:
        xc, sc = mesh.xc, mesh.sc
        xl, sl = mesh.centroid
        A = inplane_wash(xc, sc, mesh, mach)
        C = crossplane_wash(xc, np.zeros_like(sc), sc, mesh, mach)
    fin = mesh.kind >= 0
    b_sym = np.stack([-np.ones_like(xc), -2.0 * (xc - Xr) / L], axis=1)
    if rhs_sym is not None:
        b_sym = np.asarray(rhs_sym, float)
    rhs_roll = [np.where(fin, 2.0 * sc / L, 0.0)]
    for k in range(n_finsets):
        rhs_roll.append(np.where(mesh.kind == k, -np.sign(sc), 0.0))
    b_roll = np.stack(rhs_roll, axis=1)
    d_sym = np.linalg.solve(A, b_sym)
    d_roll = np.linalg.solve(A - C, b_roll)
    w = mesh.area if load_factor is None else mesh.area * np.asarray(load_factor, float)
    F_sym = d_sym * w[:, None]  # force / q along +h, horizontal plane
    F_roll = d_roll * w[:, None]
    c_n = F_sym.sum(axis=0) / S
    c_m = -((xl - Xr)[:, None] * F_sym).sum(axis=0) / (S * L)
    # both planes contribute equally to the roll moment
    c_l = 2.0 * (sl[:, None] * F_roll).sum(axis=0) / (S * L)
    c_xi = np.zeros(n_finsets)
    for k in range(n_finsets):
        on = mesh.kind == k
        # axial component of the canted fins' own normal force: F_n sin(delta) ~ F_n' delta^2
        c_xi[k] = 2.0 * np.sum(np.sign(sl[on]) * F_roll[on, 1 + k]) / S
    return PanelSolution(
        mach=float(mach),
        c_n_alpha=float(c_n[0]),
        c_m_alpha=float(c_m[0]),
        c_n_q=float(c_n[1]),
        c_m_q=float(c_m[1]),
        c_l_p=float(c_l[0]),
        c_l_delta=c_l[1:].copy(),
        c_xi_delta=c_xi,
        dcp_alpha=d_sym[:, 0].copy(),
    )
