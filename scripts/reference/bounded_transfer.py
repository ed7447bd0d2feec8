"""Reference values for the planar low-thrust transfer r = 1 -> r = 2.

Polar coordinates, mu = 1, one tangential control u:

    r'' = r phi'^2 - 1/r^2,     phi'' = -2 r' phi' / r + u / r,
    J = int_0^T 1/2 u^2 dt,     T = pi * 1.5^1.5 (Hohmann time),
    r(0)=1, phi(0)=0, r'(0)=0, phi'(0)=1,
    r(T)=2, r'(T)=0, phi'(T)=2^-1.5, phi(T) free.

(a) unbounded problem: Legendre-Gauss-Radau collocation, IPOPT tol 1e-14,
    max |u| refined on the interpolating polynomial of each interval;
(b) bounded problem |u| <= u_max, u_max = 0.6 max|u_unbounded| rounded to
    6 significant digits.  A coarse single-phase solve reveals the arc
    structure; the accurate value comes from a multi-phase collocation
    whose phase boundaries are the switching times (free NLP variables):
    u is fixed to +-u_max on saturated phases and free on the others, so
    every phase carries a smooth solution and J converges spectrally.

Run: python3 scripts/reference/bounded_transfer.py [--json]
"""

import math

import casadi as ca
import numpy as np

from colloc import NLP, Collocation, emit, ipopt_opts

T = math.pi * 1.5**1.5
X0 = np.array([1.0, 0.0, 0.0, 1.0])  # r, phi, r', phi'
XT = {0: 2.0, 2: 0.0, 3: 2.0**-1.5}  # phi(T) free
J_UNBOUNDED_KNOWN = 0.0378533826489849


def rhs(x, u):
    r, _, v, w = x[0], x[1], x[2], x[3]
    return ca.vertcat(v, w, r * w**2 - 1 / r**2, -2 * v * w / r + u / r)


def default_guess(t):
    """Spiral-like guess: r and phi' blended linearly between the orbits."""
    s = t / T
    r = 1 + s
    w = 1 + (2.0**-1.5 - 1) * s
    phi = T * (s - 0.5 * (1 - 2.0**-1.5) * s**2)
    return np.array([r, phi, 1.0 / T, w]), 0.0


def solve(phases, K, umax=None, guess=default_guess, t_switch0=(), scheme="radau",
          pin_switch=True, warm=False, free_bound=False):
    """Multi-phase collocation solve.

    phases    : list of (N_intervals, mode); mode 'free' (u a variable,
                bounded by umax if umax is given) or +1 / -1 (u = mode*umax).
    t_switch0 : initial guesses of the interior phase boundaries.
    free_bound: also bound u on free phases of a multi-phase problem (off by
                default, see below; a single phase is always bounded).
    pin_switch: impose u = +-u_max at the ends of a free phase that touch a
                saturated one.  This holds at the exact optimum (it is the
                Hamiltonian-continuity condition for the free boundary), so
                it leaves J unchanged up to discretisation error, but it fixes
                the switching times well: J alone depends on them only to
                third order, because u is continuous at a switch.
    Returns a dict with J, the boundary times and the nodal trajectories.
    """
    col = Collocation(K, scheme)
    nlp = NLP()
    nph = len(phases)
    ts = [0.0]
    for p in range(nph - 1):
        ts.append(nlp.var(f"t{p+1}", 1, t_switch0[p], 0.0, T))
    ts.append(T)

    def guess_at(t):
        return guess(float(t))

    # Node times for the initial guess use the guessed boundaries.
    tg = [0.0] + list(t_switch0) + [T]
    Xk = nlp.var("X0", 4, X0, X0, X0)
    start = "X0"  # name of the current interval's start-state block
    nodes = []  # (phase, interval, symbolic X list, symbolic U list)
    names = []  # names of the collocation-state blocks, per interval
    for p, (N, mode) in enumerate(phases):
        h = (ts[p + 1] - ts[p]) / N
        hg = (tg[p + 1] - tg[p]) / N
        for k in range(N):
            Xc, Uc = [], []
            for j in range(1, K + 1):
                tj = tg[p] + (k + col.tau[j]) * hg
                xg, ug = guess_at(tj)
                Xc.append(nlp.var(f"X_{p}_{k}_{j}", 4, xg))
                if mode == "free":
                    bounded = umax is not None and (len(phases) == 1 or free_bound)
                    lb, ub = (-umax, umax) if bounded else (-np.inf, np.inf)
                    Uc.append(nlp.var(f"U_{p}_{k}_{j}", 1, ug, lb, ub))
                else:
                    Uc.append(mode * umax)
            names.append([start] + [f"X_{p}_{k}_{j}" for j in range(1, K + 1)])
            Xall = [Xk] + Xc
            for j in range(1, K + 1):
                dx = sum(col.C[i, j] * Xall[i] for i in range(K + 1))
                nlp.eq(dx - h * rhs(Xc[j - 1], Uc[j - 1]))
                nlp.J += h * col.w[j - 1] * 0.5 * Uc[j - 1] ** 2
            Xend = sum(col.D[i] * Xall[i] for i in range(K + 1))
            last = p == nph - 1 and k == N - 1
            xg, _ = guess_at(tg[p] + (k + 1) * hg)
            if last:
                lbx = np.array([XT.get(i, -np.inf) for i in range(4)])
                ubx = np.array([XT.get(i, np.inf) for i in range(4)])
                Xk = nlp.var(f"XE_{p}_{k}", 4, xg, lbx, ubx)
            else:
                Xk = nlp.var(f"XE_{p}_{k}", 4, xg)
            nlp.eq(Xk - Xend)
            start = f"XE_{p}_{k}"
            nodes.append((p, k, Xc, Uc))
            if pin_switch and mode == "free":
                if k == 0 and p > 0 and phases[p - 1][1] != "free":
                    # u at tau = 0 is not a Radau node: extrapolate.
                    l0 = col.lagrange(col.tau[1:], np.eye(K), 0.0)[0]
                    nlp.eq(sum(l0[j] * Uc[j] for j in range(K)) - phases[p - 1][1] * umax)
                if k == N - 1 and p < nph - 1 and phases[p + 1][1] != "free":
                    assert scheme == "radau"  # last node is tau = 1
                    nlp.eq(Uc[-1] - phases[p + 1][1] * umax)

    extra = None
    if warm:
        # Start from a converged coarser solution with a tiny barrier
        # parameter: the switching times are a very flat direction of J, and
        # the default mu_init = 0.1 lets IPOPT wander along it into spurious
        # discrete minima (kink of u inside a free phase).
        extra = {"ipopt.mu_init": 1e-9, "ipopt.warm_start_init_point": "yes",
                 "ipopt.warm_start_bound_push": 1e-12,
                 "ipopt.warm_start_mult_bound_push": 1e-12}
    solver = ca.nlpsol("transfer", "ipopt", nlp.problem(), ipopt_opts(extra=extra))
    sol = solver(**nlp.bounds())
    stats = solver.stats()
    wopt = np.array(sol["x"]).ravel()
    tsw = [nlp.value(wopt, f"t{p+1}")[0] for p in range(nph - 1)]
    tb = [0.0] + tsw + [T]

    # Nodal trajectories: times, states and controls at collocation points.
    t_nodes, x_nodes, u_nodes, iv = [], [], [], []
    for (p, k, Xc, Uc), xn in zip(nodes, names):
        N, mode = phases[p]
        h = (tb[p + 1] - tb[p]) / N
        tt = tb[p] + (k + col.tau[1:]) * h
        xall = np.array([nlp.value(wopt, n) for n in xn])
        xs = xall[1:]
        if mode == "free":
            us = np.array([nlp.value(wopt, f"U_{p}_{k}_{j}")[0] for j in range(1, K + 1)])
        else:
            us = np.full(K, mode * umax)
        t_nodes.append(tt)
        x_nodes.append(xs)
        u_nodes.append(us)
        iv.append((tb[p] + k * h, h, us, xall))
    return {
        "J": float(sol["f"]),
        "status": stats["return_status"],
        "iters": stats["iter_count"],
        "t_switch": tsw,
        "t": np.concatenate(t_nodes),
        "x": np.vstack(x_nodes),
        "u": np.concatenate(u_nodes),
        "intervals": iv,
        "col": col,
    }


def max_abs_u(res):
    """max_t |u(t)| over the per-interval control interpolants.

    On each interval u is represented by the degree K-1 polynomial through
    its K collocation values; its maximum is located on a dense grid and
    polished by golden-section search.
    """
    col = res["col"]
    cp = col.tau[1:]
    best = (-1.0, None)
    s = np.linspace(0.0, 1.0, 201)
    for (t0, h, us, _) in res["intervals"]:
        vals = np.abs(col.lagrange(cp, us, s))
        i = int(np.argmax(vals))
        if vals[i] > best[0]:
            best = (vals[i], (t0, h, us, s[max(i - 1, 0)], s[min(i + 1, 200)]))
    t0, h, us, a, b = best[1]
    f = lambda z: -abs(col.lagrange(cp, us, z)[0])
    g = (math.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    for _ in range(200):
        if f(c) < f(d):
            b = d
        else:
            a = c
        c, d = b - g * (b - a), a + g * (b - a)
    z = 0.5 * (a + b)
    return -f(z), t0 + z * h


def end_values_u(res):
    """u(0) (extrapolated from the first interval) and u(T) (a Radau node)."""
    col = res["col"]
    us0 = res["intervals"][0][2]
    return col.lagrange(col.tau[1:], us0, 0.0)[0], res["intervals"][-1][2][-1]


def interp_guess(res):
    """Initial-guess function from a previous solution.

    Evaluates the previous solution's own interval polynomials (state of
    degree K through tau_0..tau_K, control of degree K-1 through the nodes),
    so a refined grid starts with residuals at the level of the previous
    discretisation error instead of a linear-interpolation error."""
    col = res["col"]
    iv = res["intervals"]
    t0s = np.array([a[0] for a in iv])

    def g(tq):
        i = int(np.clip(np.searchsorted(t0s, tq, side="right") - 1, 0, len(iv) - 1))
        t0, h, us, xall = iv[i]
        s = (tq - t0) / h
        x = col.lagrange(col.tau, xall, s)[0]
        u = col.lagrange(col.tau[1:], us, s)[0]
        return x, u

    return g


def arcs_from_single_phase(res, umax, rel=1e-5):
    """Saturated arcs of a single-phase bounded solution.

    Returns [(t_start, t_end, sign)], boundaries estimated half-way between
    the last unsaturated and the first saturated node.
    """
    t, u = res["t"], res["u"]
    sat = np.abs(u) >= umax * (1 - rel)
    arcs, i = [], 0
    while i < len(t):
        if sat[i]:
            j = i
            while j + 1 < len(t) and sat[j + 1]:
                j += 1
            ta = 0.0 if i == 0 else 0.5 * (t[i - 1] + t[i])
            tb = T if j == len(t) - 1 else 0.5 * (t[j] + t[j + 1])
            arcs.append((ta, tb, int(np.sign(u[i]))))
            i = j + 1
        else:
            i += 1
    return arcs


def phases_from_arcs(arcs, n_per_phase):
    """Phase list and interior boundary guesses for a given arc structure."""
    phases, tsw, t = [], [], 0.0
    for (ta, tb, sgn) in arcs:
        if ta > 1e-9:
            phases.append((n_per_phase, "free"))
            tsw.append(ta)
        phases.append((n_per_phase, sgn))
        if tb < T - 1e-9:
            tsw.append(tb)
        t = tb
    if t < T - 1e-9:
        phases.append((n_per_phase, "free"))
    return phases, tsw


def main():
    # (a) unbounded, two refinements for the error bars.
    ua = solve([(100, "free")], K=7)
    ub = solve([(200, "free")], K=7, guess=interp_guess(ua))
    umax_a, tmax_a = max_abs_u(ua)
    umax_b, tmax_b = max_abs_u(ub)
    u0_b, uT_b = end_values_u(ub)
    J_unb = ub["J"]

    # (b) bound, rounded to 6 significant digits.
    u_bound = float(f"{0.6 * umax_b:.6g}")

    coarse = solve([(200, "free")], K=3, umax=u_bound, guess=interp_guess(ub))
    arcs = arcs_from_single_phase(coarse, u_bound)

    # Refinement levels (intervals per phase, degree), each warm-started
    # from the previous one.  The reported value is the last level; the
    # error bar is the largest deviation of the last three from it.
    levels = [(10, 7), (20, 7), (20, 9), (20, 11)]
    runs, guess = [], interp_guess(coarse)
    tsw_guess = None
    for (n, K) in levels:
        phases, tsw0 = phases_from_arcs(arcs, n)
        if tsw_guess is not None:
            tsw0 = tsw_guess
        r = solve(phases, K, umax=u_bound, guess=guess, t_switch0=tsw0, warm=True)
        # u is unbounded on the free phases of the NLP, so check a
        # posteriori that it stays within the bound (else the arc structure
        # would be wrong).
        r["max_free_u"] = max_abs_u(r)[0]
        if r["max_free_u"] > u_bound * (1 + 1e-10) or not r["status"].startswith("Solve"):
            raise RuntimeError("multi-phase solve failed: %s, max|u| = %r"
                               % (r["status"], r["max_free_u"]))
        runs.append((n, K, r))
        guess, tsw_guess = interp_guess(r), r["t_switch"]

    Jb = runs[-1][2]["J"]
    err_b = max(abs(Jb - r["J"]) for (_, _, r) in runs[-3:])
    tsw = runs[-1][2]["t_switch"]
    tsw_err = max(abs(a - b) for (_, _, r) in runs[-3:] for a, b in zip(tsw, r["t_switch"]))
    arc_signs = [a[2] for a in arcs]
    # Saturated intervals between the optimal switching times.
    phases, _ = phases_from_arcs(arcs, 1)
    tb = [0.0] + tsw + [T]
    sat_arcs = [
        (tb[p], tb[p + 1], m) for p, (_, m) in enumerate(phases) if m != "free"
    ]

    lines = [
        "Planar transfer r=1 -> r=2, T = pi*1.5^1.5 = %.16g" % T,
        "(a) unbounded, LGR K=7:",
        "    N=100: J = %.16g  (%s, %d it)" % (ua["J"], ua["status"], ua["iters"]),
        "    N=200: J = %.16g  (%s, %d it)" % (ub["J"], ub["status"], ub["iters"]),
        "    |J - %.16g| = %.2e" % (J_UNBOUNDED_KNOWN, abs(J_unb - J_UNBOUNDED_KNOWN)),
        "    max|u| = %.15g at t = %.12g  (N=100: %.15g)" % (umax_b, tmax_b, umax_a),
        "    u(0) = %.15g, u(T) = %.15g" % (u0_b, uT_b),
        "(b) u_max = 0.6*max|u| rounded = %s" % repr(u_bound),
        "    coarse single phase (LGR K=3, N=200): J = %.12g, arcs %s"
        % (coarse["J"], [(round(a, 4), round(b, 4), s) for a, b, s in arcs]),
    ]
    for (n, K, r) in runs:
        lines.append(
            "    multi-phase %2d int/phase, K=%2d: J = %.16g  t_sw = %s  max|u| = %.12g  (%s, %d it)"
            % (n, K, r["J"], ["%.14g" % x for x in r["t_switch"]], r["max_free_u"],
               r["status"], r["iters"])
        )
    lines += [
        "    J_bounded = %.15g  +- %.1e (spread of the last three refinements)" % (Jb, err_b),
        "    switching times: %s  (+- %.1e)" % (["%.13g" % x for x in tsw], tsw_err),
        "    saturated arcs: %s"
        % ", ".join("[%.10g, %.10g] u = %s u_max" % (a, b, "+" if s > 0 else "-") for a, b, s in sat_arcs),
        "    J_unbounded = %.15g for comparison" % J_unb,
    ]
    payload = {
        "T": T,
        "J_unbounded": J_unb,
        "J_unbounded_refinement_diff": abs(ub["J"] - ua["J"]),
        "max_abs_u_unbounded": umax_b,
        "t_max_abs_u_unbounded": tmax_b,
        "max_abs_u_refinement_diff": abs(umax_b - umax_a),
        "u0_unbounded": u0_b,
        "uT_unbounded": uT_b,
        "u_max": u_bound,
        "J_bounded": Jb,
        "J_bounded_err": err_b,
        "switching_times": tsw,
        "switching_times_err": tsw_err,
        "saturated_arcs": [{"t0": a, "t1": b, "sign": s} for a, b, s in sat_arcs],
        "arc_signs": arc_signs,
        "refinements": [
            {"intervals_per_phase": n, "degree": K, "J": r["J"], "t_switch": r["t_switch"]}
            for (n, K, r) in runs
        ],
    }
    emit(lines, payload)


if __name__ == "__main__":
    main()
