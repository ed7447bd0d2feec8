"""Shared helpers for the direct-collocation reference scripts.

Everything here is plain CasADi/NumPy; the scripts build their NLPs from
these pieces so that the discretisation is written down once.
"""

import json
import sys

import casadi as ca
import numpy as np


def collocation_points(K, scheme):
    """Collocation points on (0, 1]: 'radau' (Radau IIA, last point 1) or
    'legendre' (Gauss).  Computed here because CasADi tabulates degree <= 9
    only; the roots are polished by Newton steps on the defining polynomial."""
    L = np.polynomial.legendre
    if scheme == "radau":
        # Flipped Legendre-Gauss-Radau points: roots of P_{K-1} - P_K on [-1, 1].
        c = np.zeros(K + 1)
        c[K - 1], c[K] = 1.0, -1.0
    elif scheme == "legendre":
        c = np.zeros(K + 1)
        c[K] = 1.0
    else:
        raise ValueError(scheme)
    x = np.sort(L.legroots(c).real)
    dc = L.legder(c)
    for _ in range(3):
        x = x - L.legval(x, c) / L.legval(x, dc)
    if scheme == "radau":
        x[-1] = 1.0  # exact root; the Newton step above is 0/finite there
    return 0.5 * (x + 1.0)


class Collocation:
    """Polynomial collocation on the unit interval.

    The state polynomial on one interval interpolates the start value at
    tau_0 = 0 and the K collocation points tau_1..tau_K (CasADi's
    'radau' or 'legendre' points).  Attributes:

      tau  : (K+1,) nodes, tau[0] = 0
      C    : (K+1, K+1), C[i, j] = dL_i/dtau (tau_j)  (derivative matrix)
      D    : (K+1,), D[i] = L_i(1)                   (end-point value)
      w    : (K,) quadrature weights for the K collocation points alone,
             i.e. integrals of the Lagrange basis built on tau_1..tau_K.
             For Radau points this is the Radau rule (exact to degree 2K-2),
             for Legendre points the Gauss rule (exact to degree 2K-1).
    """

    def __init__(self, degree, scheme="radau"):
        K = degree
        self.K = K
        self.scheme = scheme
        self.tau = np.append(0.0, collocation_points(K, scheme))
        t = self.tau
        # Barycentric formulas: stable for high degree, unlike expanding the
        # Lagrange basis into monomials.
        bw = np.array([1.0 / np.prod([t[i] - t[m] for m in range(K + 1) if m != i])
                       for i in range(K + 1)])
        Dm = np.zeros((K + 1, K + 1))  # Dm[j, i] = dL_i/dtau (tau_j)
        for j in range(K + 1):
            for i in range(K + 1):
                if i != j:
                    Dm[j, i] = (bw[i] / bw[j]) / (t[j] - t[i])
            Dm[j, j] = -Dm[j].sum()
        self.C = Dm.T
        self.D = self.lagrange(t, np.eye(K + 1), 1.0)[0]
        # Quadrature weights on tau_1..tau_K: integrate the Lagrange basis
        # exactly with a Gauss rule of sufficient order.
        xg, wg = np.polynomial.legendre.leggauss(K + 2)
        sg, wg = 0.5 * (xg + 1.0), 0.5 * wg
        self.w = np.array([wg @ self.lagrange(t[1:], np.eye(K)[i], sg) for i in range(K)])

    def lagrange(self, nodes, values, s):
        """Evaluate the interpolant of `values` at `nodes` in points `s`."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        out = np.zeros(s.shape + np.shape(values[0]))
        for i, ti in enumerate(nodes):
            li = np.ones_like(s, dtype=float)
            for m, tm in enumerate(nodes):
                if m != i:
                    li *= (s - tm) / (ti - tm)
            out += np.multiply.outer(li, values[i]) if np.ndim(values[i]) else values[i] * li
        return out


class NLP:
    """Tiny container that collects decision variables and constraints in
    the order they are created (this order matters for fatrop's structure
    detection, which expects stage-ordered variables and constraints)."""

    def __init__(self):
        self.w, self.w0, self.lbw, self.ubw = [], [], [], []
        self.g, self.lbg, self.ubg = [], [], []
        self.J = 0
        self.slices = {}  # name -> slice into the stacked decision vector
        self._n = 0

    def var(self, name, n, x0, lb=-np.inf, ub=np.inf):
        v = ca.SX.sym(name, n)
        self.w.append(v)
        self.slices[name] = slice(self._n, self._n + n)
        self._n += n
        self.w0 += list(np.broadcast_to(x0, (n,)).astype(float))
        self.lbw += list(np.broadcast_to(lb, (n,)).astype(float))
        self.ubw += list(np.broadcast_to(ub, (n,)).astype(float))
        return v

    def eq(self, expr, val=0.0):
        n = expr.shape[0]
        self.g.append(expr)
        self.lbg += list(np.broadcast_to(val, (n,)).astype(float))
        self.ubg += list(np.broadcast_to(val, (n,)).astype(float))

    def ineq(self, expr, lb, ub):
        n = expr.shape[0]
        self.g.append(expr)
        self.lbg += list(np.broadcast_to(lb, (n,)).astype(float))
        self.ubg += list(np.broadcast_to(ub, (n,)).astype(float))

    def problem(self):
        return {"x": ca.vertcat(*self.w), "f": self.J, "g": ca.vertcat(*self.g)}

    def bounds(self):
        return dict(x0=self.w0, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)

    def value(self, wopt, name):
        """Values of the variable block `name` in a stacked solution."""
        return np.asarray(wopt)[self.slices[name]]


def ipopt_opts(tol=1e-13, print_level=0, max_iter=3000, extra=None):
    """IPOPT options for reference solves.  The equality residuals of these
    NLPs bottom out at a few 1e-14 (roundoff), so tol is set just above that
    floor; a run stalling at the floor ends as "acceptable" at 1e-12."""
    opts = {
        "expand": True,
        "print_time": False,
        "ipopt.print_level": print_level,
        "ipopt.tol": tol,
        "ipopt.constr_viol_tol": max(tol, 1e-12),
        "ipopt.acceptable_tol": 1e-12,
        "ipopt.acceptable_constr_viol_tol": 1e-12,
        "ipopt.acceptable_iter": 10,
        "ipopt.max_iter": max_iter,
        "ipopt.sb": "yes",
    }
    if extra:
        opts.update(extra)
    return opts


def emit(summary_lines, payload):
    """Print the human summary; with --json also one JSON object last."""
    for line in summary_lines:
        print(line)
    if "--json" in sys.argv:
        print(json.dumps(payload))
