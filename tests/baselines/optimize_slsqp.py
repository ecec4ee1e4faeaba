#!/usr/bin/python3
"""SciPy SLSQP baseline for the strict formulation (thesis eq. 90) on the three-link pendulum
of ch. VI (eq. 93-101), third actuator removed, Table II tight bounds, phi = -0.4.

Same problem as the engine: min J1^2/2 over M, l, I, k (3 each) and the 2 x 6 gain matrix,
s.t. the unspecified eigenvalues' real parts <= phi (paired with the targets by optimal
assignment). Gradients are analytic: dA~/dp by complex-step differentiation of the model
(exact to round-off), dJ via the residual, d lambda via left/right eigenvectors.
Run with Debian's interpreter: /usr/bin/python3 optimize_slsqp.py TRIALS SEED
Prints one JSON line: trials, seconds, seconds per trial, J_comp quartiles, phi-met fraction.
"""
import json
import sys
import time

import numpy as np
from scipy.optimize import linear_sum_assignment, minimize

N_LINKS, G = 3, 9.81
ACTUATED = [0, 1]
LAM = -0.1 + 0.5j * np.pi
XS = np.array([1, np.exp(1j * np.pi / 4), np.exp(1j * np.pi / 2)])
X = np.stack([np.concatenate([LAM * XS, XS]), np.conj(np.concatenate([LAM * XS, XS]))], axis=1)
L = np.array([LAM, np.conj(LAM)])
PHI = -0.4
TIGHT = [(0.01, 0.05)] * 6 + [(0.01, 0.011)] * 3 + [(0.01, 0.05)] * 3 + [(-0.1, 0.1)] * 12


def a_tilde(p):
    n = N_LINKS
    m, l, inertia, k = p[0:3], p[3:6], p[6:9], p[9:12]
    gains = p[12:].reshape(len(ACTUATED), 2 * n)
    beyond = np.concatenate([np.cumsum(m[::-1])[::-1], [0]])
    mm = np.zeros((n, n), dtype=p.dtype)
    for i in range(n):
        mm[i, i] = inertia[i] + m[i] * (l[i] / 2) ** 2 + l[i] ** 2 * beyond[i + 1]
        for j in range(i + 1, n):
            mm[i, j] = mm[j, i] = l[i] * (m[j] * l[j] / 2 + l[j] * beyond[j + 1])
    d = np.zeros((n, n), dtype=p.dtype)
    for i in range(n):
        d[i, i] = -k[i] - G * l[i] * (m[i] / 2 + beyond[i + 1])
        if i + 1 < n:
            d[i, i] -= k[i + 1]
            d[i, i + 1] = d[i + 1, i] = k[i + 1]
    s = np.zeros((n, len(ACTUATED)))
    for c, a in enumerate(ACTUATED):
        s[a, c] = 1
    top = np.linalg.solve(mm, np.concatenate([np.zeros((n, n)), d], axis=1) - s @ gains)
    return np.concatenate([top, np.concatenate([np.eye(n), np.zeros((n, n))], axis=1)])


def jacobian(p):  # complex step: d vec(A~)/dp, exact to round-off
    h = 1e-30
    cols = []
    for i in range(p.size):
        q = p.astype(complex)
        q[i] += 1j * h
        cols.append(a_tilde(q).imag.ravel() / h)
    return np.stack(cols, axis=1)


def split(eig):
    cost = np.abs(L[:, None] - eig[None, :])
    _, cols = linear_sum_assignment(cost)
    rest = [i for i in range(eig.size) if i not in set(cols)]
    return sorted(rest, key=lambda i: -eig[i].real)


def objective(p):
    a = a_tilde(p)
    r = a @ X - X * L
    w = (np.conj(r) @ X.T).real
    return 0.5 * np.vdot(r, r).real, jacobian(p).T @ w.ravel()


def constraint(p):
    eig = np.linalg.eigvals(a_tilde(p))
    return np.array([PHI - eig[i].real for i in split(eig)])


def constraint_jac(p):
    a = a_tilde(p)
    eig, v = np.linalg.eig(a)
    w = np.linalg.inv(v)
    jac = jacobian(p)
    rows = [-(jac.T @ np.outer(w[i], v[:, i]).real.ravel()) for i in split(eig)]
    return np.array(rows)


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    rng = np.random.default_rng(seed)
    lo, hi = np.array(TIGHT).T
    js, met = [], 0
    t0 = time.perf_counter()
    for _ in range(trials):
        x0 = rng.uniform(lo, hi)
        res = minimize(objective, x0, jac=True, method="SLSQP", bounds=TIGHT,
                       constraints=[{"type": "ineq", "fun": constraint, "jac": constraint_jac}],
                       options={"maxiter": 500, "ftol": 1e-10})
        r = a_tilde(res.x) @ X - X * L
        js.append(float(np.sqrt(np.vdot(r, r).real)))
        met += bool(constraint(res.x).min() >= -1e-6)
    secs = time.perf_counter() - t0
    q = np.percentile(js, [0, 25, 50, 75, 100]).tolist()
    print(json.dumps({"trials": trials, "seconds": secs, "seconds_per_trial": secs / trials,
                      "j_comp": dict(zip(["min", "q1", "median", "q3", "max"], q)),
                      "phi_met_fraction": met / trials}))


if __name__ == "__main__":
    main()
