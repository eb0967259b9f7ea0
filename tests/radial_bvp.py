"""Independent reference: the radial boundary-value problem of a thick sphere or
cylinder (plane strain) of compressible neo-Hookean material under follower
pressures, solved with scipy's solve_bvp. Written here, in the tests, from the
1D equilibrium equation, using nothing of nucdeform but the Lame formula.

Unknowns r(R) and lambda_r = dr/dR; n_h = 2 hoop directions for the sphere,
1 for the cylinder (lambda_z = 1). With ln J = ln lambda_r + n_h ln lambda_t,

    P_r = mu (lambda_r - 1/lambda_r) + lam ln J / lambda_r,
    P_t = mu (lambda_t - 1/lambda_t) + lam ln J / lambda_t,
    dP_r/dR + n_h (P_r - P_t) / R = 0,

and the Cauchy radial stress sigma_r = P_r / lambda_t^n_h equals minus the
pressure on each face.
"""

import numpy as np
from scipy.integrate import solve_bvp


def lame(E, nu):
    return E / (2 * (1 + nu)), E * nu / ((1 + nu) * (1 - 2 * nu))


def radial_solution(
    shape, inner_radius, outer_radius, E, nu, p_inner=0.0, p_outer=0.0, nodes=400, continuation_steps=10
):
    """Deformed radius r(R) as a callable, from solve_bvp (tolerance 1e-10)."""
    n_h = {"sphere": 2, "cylinder": 1}[shape]
    mu, lam = lame(E, nu)

    def stresses(R, r, lr):
        lt = r / R
        lnJ = np.log(lr) + n_h * np.log(lt)
        Pr = mu * (lr - 1 / lr) + lam * lnJ / lr
        Pt = mu * (lt - 1 / lt) + lam * lnJ / lt
        return lt, lnJ, Pr, Pt

    def rhs(R, y):
        r, lr = y
        lt, lnJ, Pr, Pt = stresses(R, r, lr)
        dPr_dlr = mu * (1 + 1 / lr**2) + lam * (1 - lnJ) / lr**2
        dPr_dlt = n_h * lam / (lr * lt)
        dlt = (lr - lt) / R
        dlr = -(n_h * (Pr - Pt) / R + dPr_dlt * dlt) / dPr_dlr
        return np.vstack([lr, dlr])

    def bc(ya, yb):
        _, _, Pa, _ = stresses(inner_radius, ya[0], ya[1])
        _, _, Pb, _ = stresses(outer_radius, yb[0], yb[1])
        return np.array(
            [
                Pa + p_inner * (ya[0] / inner_radius) ** n_h,
                Pb + p_outer * (yb[0] / outer_radius) ** n_h,
            ]
        )

    # continuation in the pressures from the undeformed state
    R = np.linspace(inner_radius, outer_radius, nodes)
    y = np.vstack([R, np.ones_like(R)])
    target = (p_inner, p_outer)
    for s in np.linspace(0.0, 1.0, continuation_steps + 1)[1:]:
        p_inner, p_outer = s * target[0], s * target[1]
        sol = solve_bvp(rhs, bc, R, y, tol=1e-10, max_nodes=100000)
        assert sol.success, sol.message
        y = sol.sol(R)
    return lambda X: sol.sol(X)[0]
