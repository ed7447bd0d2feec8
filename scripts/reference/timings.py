"""CasADi + IPOPT / fatrop timings on the two reference problems.

Discretisation (the same for every solver): uniform grid of N intervals,
Legendre (Gauss) collocation of degree 3, the control a variable at each
collocation point, cost by the Gauss rule.  Variables and constraints are
stage-ordered, which is what fatrop's structure detection needs:

    stage k:   x_k, then w_k = (3 collocation states, 3 controls)
    stage k constraints: the continuity x_{k+1} - sum_i D_i X_{k,i} = 0,
               then [initial condition (k = 0)], the collocation
               equations and |u| <= u_max (bounded transfer);
    last stage: x_N with the terminal conditions.

Boundary conditions and the control bound are written as constraints g,
never as variable bounds.  Problems:

  transfer : bounded low-thrust transfer of bounded_transfer.py (u_max = 0.158391)
  tracking : LQ tracking of tracking.py, final state free

Solvers: IPOPT (MUMPS), IPOPT with the NLP functions JIT-compiled by gcc -O3,
fatrop with structure_detection 'auto', and fatrop with the same JIT (JIT
variants only up to N = 80: the compile time grows quickly).  Each
NLP is built (and compiled) once; one warm-up solve is excluded; the wall
time of the solve call is the median of REPEATS solves from the same
initial guess.

Run: python3 scripts/reference/timings.py [--json] [--quick]
"""

import math
import os
import shutil
import statistics
import sys
import tempfile
import time

import casadi as ca
import numpy as np

from colloc import NLP, Collocation, emit

T_TRANSFER = math.pi * 1.5**1.5
U_MAX = 0.158391
J_TRANSFER = 0.05092164941743  # bounded_transfer.py, +- 3e-14
J_TRACKING = 4.1360100257829737869437395041913  # tracking.py, variant free
Q_TRACK = 10.0
T_TRACK = 3.0
TOL = 1e-10  # solver tolerance, well below the J errors that are measured

NS = [10, 20, 40, 80, 160, 320]
NS_JIT = [10, 20, 40, 80]  # gcc -O3 on the generated C gets slow beyond this
REPEATS = 5


def transfer_model():
    def f(x, u):
        r, v, w = x[0], x[2], x[3]
        return ca.vertcat(v, w, r * w**2 - 1 / r**2, -2 * v * w / r + u / r)

    def guess(t):
        s = t / T_TRANSFER
        return [1 + s, T_TRANSFER * (s - 0.5 * (1 - 2.0**-1.5) * s**2),
                1.0 / T_TRANSFER, 1 + (2.0**-1.5 - 1) * s]

    return {
        "name": "transfer", "nx": 4, "T": T_TRANSFER, "f": f,
        "L": lambda x, u, t: 0.5 * u**2,
        "x0": [1.0, 0.0, 0.0, 1.0],
        "xT_idx": [0, 2, 3], "xT": [2.0, 0.0, 2.0**-1.5],
        "umax": U_MAX, "guess": guess, "J_ref": J_TRANSFER,
    }


def tracking_model():
    return {
        "name": "tracking", "nx": 2, "T": T_TRACK,
        "f": lambda x, u: ca.vertcat(x[1], u),
        "L": lambda x, u, t: 0.5 * Q_TRACK * (x[0] - ca.sin(2 * t)) ** 2 + 0.5 * u**2,
        "x0": [0.0, 0.0], "xT_idx": [], "xT": [],
        "umax": None, "guess": lambda t: [0.0, 0.0], "J_ref": J_TRACKING,
    }


def build(model, N, K=3):
    """Stage-ordered NLP.  fatrop's 'auto' detection reads the stage
    structure off the constraint Jacobian: each stage's rows must start
    with the continuity constraint x_{k+1} - (...) = 0 (identity in
    x_{k+1}), followed by that stage's other constraints, which may depend
    on x_k and w_k only."""
    col = Collocation(K, "legendre")
    nx, h = model["nx"], model["T"] / N
    nlp = NLP()
    X = nlp.var("x0", nx, model["guess"](0.0))
    for k in range(N):
        t0 = k * h
        Xc = [nlp.var(f"xc{k}_{j}", nx, model["guess"](t0 + col.tau[j] * h))
              for j in range(1, K + 1)]
        Uc = [nlp.var(f"u{k}_{j}", 1, 0.0) for j in range(1, K + 1)]
        Xall = [X] + Xc
        Xnext = nlp.var(f"x{k+1}", nx, model["guess"](t0 + h))
        nlp.eq(Xnext - sum(col.D[i] * Xall[i] for i in range(K + 1)))
        if k == 0:
            nlp.eq(X - ca.DM(model["x0"]))
        for j in range(1, K + 1):
            tj = t0 + col.tau[j] * h
            dx = sum(col.C[i, j] * Xall[i] for i in range(K + 1))
            nlp.eq(dx - h * model["f"](Xc[j - 1], Uc[j - 1]))
            nlp.J += h * col.w[j - 1] * model["L"](Xc[j - 1], Uc[j - 1], tj)
        if model["umax"] is not None:
            nlp.ineq(ca.vertcat(*Uc), -model["umax"], model["umax"])
        X = Xnext
    if model["xT_idx"]:
        nlp.eq(ca.vertcat(*[X[i] for i in model["xT_idx"]]) - ca.DM(model["xT"]))
    return nlp


def make_solver(nlp, solver, jit):
    opts = {"expand": True, "print_time": False}
    if jit:
        opts.update({"jit": True, "compiler": "shell",
                     "jit_options": {"compiler": "gcc", "flags": ["-O3"], "verbose": False,
                                     "directory": os.getcwd() + os.sep}})
    if solver == "ipopt":
        opts.update({"ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": TOL,
                     "ipopt.max_iter": 1000})
    else:
        # 'auto' structure detection needs to know which rows of g are
        # equalities (continuity constraints are found among them).
        eq = [bool(lo == up) for lo, up in zip(nlp.lbg, nlp.ubg)]
        opts.update({"structure_detection": "auto", "equality": eq, "debug": False,
                     "fatrop": {"print_level": 0, "tol": TOL, "max_iter": 1000}})
    return ca.nlpsol("s", solver, nlp.problem(), opts)


def run(model, N, solver, jit):
    nlp = build(model, N)
    t_build = time.perf_counter()
    S = make_solver(nlp, solver, jit)
    t_build = time.perf_counter() - t_build
    args = nlp.bounds()
    S(**args)  # warm-up, not timed
    times, sols = [], []
    for _ in range(REPEATS):
        t = time.perf_counter()
        sol = S(**args)
        times.append(time.perf_counter() - t)
        sols.append(sol)
    st = S.stats()
    J = float(sols[-1]["f"])
    return {
        "N": N, "J": J, "relerr": abs(J - model["J_ref"]) / model["J_ref"],
        "iters": st.get("iter_count", -1), "status": st.get("return_status", "?"),
        "success": bool(st.get("success", False)),
        "time": statistics.median(times), "build_time": t_build,
    }


def time_to_reach(rows, target):
    """(N, time) of the smallest N with relerr <= target, and a log-log
    interpolation of time against error between the last grid above the
    target and the first one at or below it."""
    prev = None
    for r in rows:
        if r["success"] and r["relerr"] <= target:
            if prev is None:
                return r["N"], r["time"], r["time"]
            le0, le1 = math.log(prev["relerr"]), math.log(r["relerr"])
            lt0, lt1 = math.log(prev["time"]), math.log(r["time"])
            s = (math.log(target) - le0) / (le1 - le0)
            return r["N"], r["time"], math.exp(lt0 + s * (lt1 - lt0))
        prev = r if r["success"] else prev
    return None, None, None


def main():
    global NS, NS_JIT
    if "--quick" in sys.argv:
        NS, NS_JIT = NS[:3], NS_JIT[:2]
    # The JIT writes its C sources and objects to the working directory:
    # keep them in a scratch directory.
    scratch = tempfile.mkdtemp(prefix="ocp-timings-")
    cwd = os.getcwd()
    os.chdir(scratch)
    try:
        _main()
    finally:
        os.chdir(cwd)
        shutil.rmtree(scratch, ignore_errors=True)


def _main():
    variants = [("ipopt", False), ("ipopt", True), ("fatrop", False), ("fatrop", True)]
    results = {}
    lines = ["Legendre collocation degree 3, uniform grid, u at collocation points; "
             "median of %d solves (warm-up excluded), tol %g; 2-core machine, "
             "possibly loaded." % (REPEATS, TOL)]
    for model in (transfer_model(), tracking_model()):
        for solver, jit in variants:
            key = f"{model['name']}/{solver}{'-jit' if jit else ''}"
            rows = []
            for N in (NS_JIT if jit else NS):
                try:
                    rows.append(run(model, N, solver, jit))
                except Exception as e:  # keep going, report the failure
                    rows.append({"N": N, "error": str(e).splitlines()[-1][:200],
                                 "success": False})
            results[key] = rows
            lines.append(key)
            for r in rows:
                if "error" in r:
                    lines.append("  N=%4d  FAILED: %s" % (r["N"], r["error"]))
                else:
                    lines.append(
                        "  N=%4d  relerr %.2e  iters %3d  solve %9.3f ms  build %6.2f s  %s"
                        % (r["N"], r["relerr"], r["iters"], 1e3 * r["time"],
                           r["build_time"], r["status"]))
            for target in (1e-6, 1e-8):
                n, t_n, t_i = time_to_reach(rows, target)
                if n is None:
                    lines.append("  relerr <= %g: not reached on this list" % target)
                else:
                    lines.append("  relerr <= %g: first at N=%d (%.3f ms); log-log interp. %.3f ms"
                                 % (target, n, 1e3 * t_n, 1e3 * t_i))
                results[key + f"/reach_{target:g}"] = {"N": n, "time_at_N": t_n,
                                                       "time_interp": t_i}
            print("\n".join(lines[-(len(rows) + 3):]), file=sys.stderr, flush=True)
    emit(lines, {"Ns": NS, "Ns_jit": NS_JIT, "repeats": REPEATS, "tol": TOL,
                 "results": results})


if __name__ == "__main__":
    main()
