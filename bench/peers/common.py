"""Shared helpers of the Python peers (bench/peers/): the point set, the model, agreement.

The model is the one every peer integrates (DESIGN.md §2): the in-plane base orbit
(P_i, P_k, L_j) of a planar mode and the 3x3 out-of-plane fundamental matrix, Phi' = A Phi,
with A the block (p_j, l_i, l_k) of the Jacobian of the Kirchhoff equations
P' = P x w, L' = L x w + P x u (w = L/I, u = P/M; paper eq. kirchcomp). The equations are
quadratic, so A = P_i A_Pi + P_k A_Pk + L_j A_Lj with three constant matrices; a user
computes them once from the analytic Jacobian, as here.
"""

import json
import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
POINTS = os.path.join(HERE, "points.json")
AXES = "abc"


def load_points(path=POINTS):
    with open(path) as fh:
        return json.load(fh)


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def kirchhoff_jacobian(x, M, I):
    """Jacobian of (P x w, L x w + P x u) at x = (P, L), w = L/I, u = P/M."""
    P, L = x[:3], x[3:]
    w, u = L / I, P / M
    J = np.zeros((6, 6))
    J[:3, :3] = -skew(w)                                   # d(P x w)/dP
    J[:3, 3:] = skew(P) @ np.diag(1.0 / I)                 # d(P x w)/dL
    J[3:, :3] = -skew(u) + skew(P) @ np.diag(1.0 / M)      # d(P x u)/dP
    J[3:, 3:] = -skew(w) + skew(L) @ np.diag(1.0 / I)      # d(L x w)/dL
    return J


def mode_model(point, M, I):
    """(A_coeff[3,3,3], c) for the point's mode: A = sum_n base[n] A_coeff[n], and the
    in-plane equations P_i' = -c0 L_j P_k, P_k' = c0 L_j P_i, L_j' = c1 P_i P_k."""
    M, I = np.asarray(M, float), np.asarray(I, float)
    j, i, k = point["j"], point["i"], point["k"]
    idx = [j, 3 + i, 3 + k]
    coeff = np.zeros((3, 3, 3))
    for n, b in enumerate([i, k, 3 + j]):
        x = np.zeros(6)
        x[b] = 1.0
        coeff[n] = kirchhoff_jacobian(x, M, I)[np.ix_(idx, idx)]
    # s = (e_j x e_k) . e_i
    s = float(np.dot(np.cross(np.eye(3)[j], np.eye(3)[k]), np.eye(3)[i]))
    c0 = s / I[j]
    c1 = s * (1.0 / M[i] - 1.0 / M[k])
    return coeff, np.array([c0, c1])


def period(point, M, I, ellipk):
    """tau from the closed form (DESIGN.md §2), with the caller's K(m) (parameter m)."""
    j, i, k = point["j"], point["i"], point["k"]
    r = point["r"]
    gamma = (r / 2) / M[k]
    eta = np.sqrt(2 * (1 - gamma) / I[j])
    m = gamma / (1 - gamma) * (M[k] - M[i]) / M[i]
    return float(4 * ellipk(m) / eta if m < 1 else 4 * ellipk(1 / m) / (np.sqrt(m) * eta))


def initial_state(point, I, M):
    j, k = point["j"], point["k"]
    r = point["r"]
    y0 = np.zeros(12)
    y0[1] = np.sqrt(r)
    y0[2] = np.sqrt(I[j] * (2 - r / M[k]))
    y0[3:] = np.eye(3).ravel()
    return y0


def rel_diff(a, b):
    return abs(a - b) / max(1.0, abs(b))


def median_time(fn, repeats, min_time=0.0):
    """Median wall time of fn() over `repeats` runs (at least min_time seconds in all)."""
    ts = []
    t_start = time.perf_counter()
    while len(ts) < repeats or time.perf_counter() - t_start < min_time:
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
        if len(ts) >= 10 * repeats:
            break
    return float(np.median(ts))
