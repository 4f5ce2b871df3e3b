"""How far each explicit method's step reaches where the step is held by stability.

For the weakly damped pitching of the paper rocket (the largest eigenvalues of the field's
Jacobian along the nominal flight at cants (0.5°, 0.1°): -2.2 ± 31.5i 1/s at 5 s and
-0.8 ± 20.5i at 30 s, ``benchmarks/RESULTS.md``) this prints, per diffrax tableau, the largest
r such that |R(r λ/|λ|)| <= 1 (R the method's stability function, from its Butcher tableau:
R(z) = 1 + z bᵀ (I - zA)⁻¹ 1), and the field evaluations that the method spends per unit of
|λ| t there (evaluations per step / r; FSAL methods reuse their last stage).

    python benchmarks/stability_per_evaluation.py
"""

import json

import diffrax
import numpy as np

EIGENVALUES = {"5 s": complex(-2.2, 31.5), "30 s": complex(-0.8, 20.5)}
METHODS = {
    "tsit5": diffrax.Tsit5(),
    "dopri5": diffrax.Dopri5(),
    "dopri8": diffrax.Dopri8(),
    "bosh3": diffrax.Bosh3(),
    "heun": diffrax.Heun(),
}


def stability_function(tableau, z):
    rows = [np.zeros(0)] + [np.asarray(row) for row in tableau.a_lower]
    stages = len(rows)
    a = np.zeros((stages, stages))
    for i in range(1, stages):
        a[i, :i] = rows[i]
    b = np.asarray(tableau.b_sol)
    return 1 + z * b @ np.linalg.solve(np.eye(stages) - z * a, np.ones(stages))


def reach(tableau, direction, r_max=12.0, points=24_000):
    """The largest r on a grid of ``points`` in (0, r_max] up to which |R(r direction)| <= 1."""
    last = 0.0
    for r in np.linspace(r_max / points, r_max, points):
        if abs(stability_function(tableau, r * direction)) > 1 + 1e-12:
            break
        last = r
    return last


def main():
    for name, method in METHODS.items():
        tableau = method.tableau
        evaluations = len(tableau.a_lower) + 1 - (1 if tableau.fsal else 0)
        row = {"method": name, "evaluations_per_step": evaluations}
        for label, eigenvalue in EIGENVALUES.items():
            r = reach(tableau, eigenvalue / abs(eigenvalue))
            row[f"reach at {label}"] = round(r, 3)
            row[f"evaluations per unit |lambda| t at {label}"] = round(evaluations / r, 3)
        print(json.dumps(row))


if __name__ == "__main__":
    main()
