"""Sub-cell refinement of the best lattice pose on the interpolated likelihood field.

The lattice optimum is good to a cell and an angular step. Refinement
minimises ``sum_j (1 - f(R(theta) q_j + t))^2`` with ``f`` the likelihood
field interpolated bilinearly between cell centres, in [0, 1] (the residual of
Cartographer's Ceres scan matcher, Hess et al. 2016), by Levenberg-Marquardt
from the lattice pose. The result is kept only when it lowers the cost and
stays within ``box`` lattice steps of the start; otherwise the lattice pose
stands.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from baselines.csm.lookup import QMAX, LikelihoodField

__all__ = ["refine_pose", "interpolated_cost"]


@nb.njit(cache=True, nogil=True)
def _cost_grad(table, affine, pts, pose, qinv, want_j):
    h, w = table.shape
    m = pts.shape[0]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    cost = 0.0
    jtj = np.zeros((3, 3))
    jtr = np.zeros(3)
    for j in range(m):
        qx, qy = pts[j, 0], pts[j, 1]
        x = c * qx - s * qy + pose[0]
        y = s * qx + c * qy + pose[1]
        u = affine[0, 0] * x + affine[0, 1] * y + affine[0, 2] - 0.5  # row, relative to cell centres
        v = affine[1, 0] * x + affine[1, 1] * y + affine[1, 2] - 0.5
        r0 = int(np.floor(u))
        c0 = int(np.floor(v))
        if r0 < 0 or c0 < 0 or r0 + 1 >= h or c0 + 1 >= w:
            cost += 1.0  # far outside the reference: residual 1, no gradient
            continue
        fu = u - r0
        fv = v - c0
        t00 = table[r0, c0] * qinv
        t01 = table[r0, c0 + 1] * qinv
        t10 = table[r0 + 1, c0] * qinv
        t11 = table[r0 + 1, c0 + 1] * qinv
        f = (1 - fu) * ((1 - fv) * t00 + fv * t01) + fu * ((1 - fv) * t10 + fv * t11)
        res = 1.0 - f
        cost += res * res
        if want_j:
            dfu = (1 - fv) * (t10 - t00) + fv * (t11 - t01)
            dfv = (1 - fu) * (t01 - t00) + fu * (t11 - t10)
            # d f / d (x, y) through the affine map
            dfx = dfu * affine[0, 0] + dfv * affine[1, 0]
            dfy = dfu * affine[0, 1] + dfv * affine[1, 1]
            # d (x, y) / d theta
            dxt = -s * qx - c * qy
            dyt = c * qx - s * qy
            jac0 = -dfx
            jac1 = -dfy
            jac2 = -(dfx * dxt + dfy * dyt)
            jv = (jac0, jac1, jac2)
            for a in range(3):
                jtr[a] += jv[a] * res
                for b in range(3):
                    jtj[a, b] += jv[a] * jv[b]
    return cost, jtj, jtr


@nb.njit(cache=True, nogil=True)
def _prior_terms(pose, prior):
    """The prior's share of the cost and its Gauss-Newton terms; ``prior`` = (mean x, y, theta, std_m, std_rad,
    weight, outlier), weight 0 for none. Per axis the cost is ``weight * nats`` of the (1 - w) N + w mixture, whose
    curvature is the Gaussian's times the Gaussian's responsibility (a slip far from the mean pulls nothing)."""
    cost = 0.0
    jtj = np.zeros((3, 3))
    jtr = np.zeros(3)
    weight, outlier = prior[5], prior[6]
    if weight <= 0.0:
        return cost, jtj, jtr
    for a in range(3):
        d = pose[a] - prior[a]
        std = prior[3]
        if a == 2:
            d = (d + np.pi) % (2.0 * np.pi) - np.pi
            std = prior[4]
        q = 0.5 * (d / std) ** 2
        if outlier > 0.0:
            g = (1.0 - outlier) * np.exp(-q)
            nats = -np.log(g + outlier)
            resp = g / (g + outlier)
        else:
            nats, resp = q, 1.0
        cost += weight * nats
        jtj[a, a] += weight * resp / (std * std)
        jtr[a] += weight * resp * d / (std * std)
    return cost, jtj, jtr


@nb.njit(cache=True, nogil=True)
def _total(table, affine, pts, pose, qinv, prior):
    cost, jtj, jtr = _cost_grad(table, affine, pts, pose, qinv, True)
    pc, pj, pr = _prior_terms(pose, prior)
    return cost + pc, jtj + pj, jtr + pr


@nb.njit(cache=True, nogil=True)
def _lm(table, affine, pts, pose0, iters, qinv, prior):
    pose = pose0.copy()
    cost, jtj, jtr = _total(table, affine, pts, pose, qinv, prior)
    lam = 1e-3
    for _ in range(iters):
        a = jtj.copy()
        for i in range(3):
            a[i, i] += lam * (jtj[i, i] + 1e-9)
        step = np.linalg.solve(a, -jtr)
        cand = pose + step
        c2, j2, r2 = _total(table, affine, pts, cand, qinv, prior)
        if c2 < cost:
            rel = (cost - c2) / max(cost, 1e-12)
            pose, cost, jtj, jtr = cand, c2, j2, r2
            lam = max(lam * 0.3, 1e-7)
            if rel < 1e-9:
                break
        else:
            lam *= 10.0
            if lam > 1e6:
                break
    return pose, cost


def interpolated_cost(field: LikelihoodField, points, pose) -> float:
    """``sum_j (1 - f_j)^2`` of query points (M, 2) at ``pose`` (3,)."""
    pts = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 2))
    cost, _, _ = _cost_grad(field.table, field.affine, pts, np.asarray(pose, np.float64), 1.0 / QMAX, False)
    return float(cost)


NO_PRIOR = np.zeros(7)


def refine_pose(field: LikelihoodField, points, pose0, box_m: float, box_rad: float,
                iterations: int = 20, prior=None) -> tuple[np.ndarray, bool]:
    """Refined pose (3,) and whether the refinement was kept.

    ``prior``: (mean (3,), std_m, std_rad, weight, outlier) adds ``weight`` x the prior's nats (per axis a
    ``(1 - outlier) N + outlier`` mixture, as the search's ``score_prior``) to the cost, so that the refinement
    keeps maximising likelihood x prior instead of the likelihood alone.
    """
    pts = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 2))
    pose0 = np.asarray(pose0, np.float64).reshape(3)
    pr = NO_PRIOR
    if prior is not None:
        mean, std_m, std_rad, weight, outlier = prior
        pr = np.array([*np.asarray(mean, np.float64).reshape(3), std_m, std_rad, weight, outlier], np.float64)
    pose, cost = _lm(field.table, field.affine, pts, pose0, iterations, 1.0 / QMAX, pr)
    start = interpolated_cost(field, pts, pose0) + _prior_terms(pose0, pr)[0]
    d = pose - pose0
    ok = (np.all(np.isfinite(pose)) and cost <= start and abs(d[0]) <= box_m and abs(d[1]) <= box_m
          and abs(d[2]) <= box_rad)
    return (pose if ok else pose0), bool(ok)
