#!/usr/bin/env python3
"""Performance anchor for the inverse-design benchmark "recover_ks2".

Recover the log-radius knots of a 2D kinetic shape (periodic cubic spline in
log R, 16 knots) from the platform displacement it produces, using the
paper-literal platform model of "Two-Dimensional Kinetic Shape Dynamics"
(Section 4).  See docs/benchmark_recover_ks2.md for the exact definition.

Anchors (all solve the same problem, same data, same forward integrator):
  lsq_trf_*      SciPy least_squares trf, bounds on p only, default 2-point FD Jacobian;
                 _python: pure-Python RK4 sim per column, _numpy_batched: numpy sim, the 16
                 FD columns evaluated as ONE vectorised batch (scipy `workers` hook);
                 _xscale_jac: same with x_scale='jac'
  slsqp_*        SciPy SLSQP on f, bounds + 768 inequality constraints, FD gradients
  ca_*           CasADi + IPOPT: SX (fully unrolled graph), MX (SX block + mapaccum),
                 INT (casadi integrator 'rk'), MX_jit; Hessian exact / L-BFGS / Gauss-Newton
                 (custom hess_lag), with IPOPT's default (monotone) or adaptive mu strategy

Run (a venv with numpy, scipy, casadi):  python recover_ks2.py [--reps N] [--quick] [--no-jit] [--no-casadi] [--no-scipy]
Writes recover_ks2_results.json next to this file.
"""
import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

import numpy as np
import scipy
from scipy.optimize import least_squares, minimize
from scipy.special import i0

from ipopt_callback import make_callback

# ----------------------------------------------------------------------------
# Problem constants (SI units, angles in rad)
# ----------------------------------------------------------------------------
RHO, THK = 633.0, 0.0159          # plate density [kg/m^3], thickness [m]
FV, MPLAT = 120.0, 2.50           # vertical force [N], platform mass [kg]
MU_S, MU_K, CF, VEPS = 0.350, 0.125, 9.0, 0.01
H = 1.0 / 1200.0                  # RK4 step [s]
NSTEP = 960                       # 0 .. 0.8 s
OUT_EVERY = 10                    # samples at t_k = k/120
NOUT = NSTEP // OUT_EVERY         # 96
THETA0 = 4.9
R0_TRUE, A_TRUE = 0.127, 0.71     # R_true = R0 exp(-A cos theta)
NK = 16
TWO_PI = 2.0 * math.pi
HK = TWO_PI / NK
KNOTS = HK * np.arange(NK)
RMIN, RMAX = 0.02, 0.40
NCHECK = 256
TARGET_RMS = 5e-4
PLO, PHI = math.log(RMIN), math.log(RMAX)
P0 = math.log(R0_TRUE) - 0.30 * np.cos(KNOTS)
JFAC = RHO * THK / 4.0

# ----------------------------------------------------------------------------
# Periodic cubic spline (uniform knots) as a linear map p -> piece coefficients
#   on [theta_j, theta_j + HK], s = theta - theta_j:
#   S = c0 + c1 s + c2 s^2 + c3 s^3,   coef[j, k] = sum_m LMAT[j, k, m] p_m
# ----------------------------------------------------------------------------
def _spline_matrix():
    eye = np.eye(NK)
    A = 4 * eye + np.roll(eye, 1, 1) + np.roll(eye, -1, 1)          # M_{j-1}+4M_j+M_{j+1}
    D2 = -2 * eye + np.roll(eye, 1, 1) + np.roll(eye, -1, 1)
    Mmap = np.linalg.solve(A, 6.0 / HK**2 * D2)                     # moments M = Mmap p
    Mnext = np.roll(Mmap, -1, 0)
    Pnext = np.roll(eye, -1, 0)
    L = np.zeros((NK, 4, NK))
    L[:, 0, :] = eye
    L[:, 1, :] = (Pnext - eye) / HK - HK * (2 * Mmap + Mnext) / 6.0
    L[:, 2, :] = Mmap / 2.0
    L[:, 3, :] = (Mnext - Mmap) / (6.0 * HK)
    return L


LMAT = _spline_matrix()
LFLAT = LMAT.reshape(NK * 4, NK)          # row j*4+k


def _eval_matrices(thetas):
    """Matrices E0,E1,E2 (n x 16): S, S', S'' at fixed angles = E @ p."""
    u = np.mod(thetas, TWO_PI)
    i = np.minimum((u / HK).astype(int), NK - 1)
    s = (u - i * HK)[:, None]
    Li = LMAT[i]                                       # n x 4 x 16
    E0 = Li[:, 0] + s * (Li[:, 1] + s * (Li[:, 2] + s * Li[:, 3]))
    E1 = Li[:, 1] + s * (2 * Li[:, 2] + 3 * s * Li[:, 3])
    E2 = 2 * Li[:, 2] + 6 * s * Li[:, 3]
    return E0, E1, E2


# Gauss-Legendre, 4 points per knot interval (64 points) for J_O
_glx, _glw = np.polynomial.legendre.leggauss(4)
GL_THETA = (KNOTS[:, None] + 0.5 * HK * (1 + _glx[None, :])).ravel()
GL_W = np.tile(0.5 * HK * _glw, NK)
EGL = _eval_matrices(GL_THETA)[0]
# constraint check angles
CHECK_THETA = TWO_PI * np.arange(NCHECK) / NCHECK
EC0, EC1, EC2 = _eval_matrices(CHECK_THETA)


def J_O_of_p(p):
    return JFAC * float(GL_W @ np.exp(4.0 * (EGL @ p)))


def constraints_np(p):
    """768 inequalities g >= 0: R-0.02, 0.40-R, R^2 + 2R'^2 - R R''."""
    S, S1, S2 = EC0 @ p, EC1 @ p, EC2 @ p
    R = np.exp(S)
    R1 = R * S1
    R2 = R * (S2 + S1 * S1)
    return np.concatenate([R - RMIN, RMAX - R, R * R + 2 * R1 * R1 - R * R2])


# ----------------------------------------------------------------------------
# Forward simulations
# ----------------------------------------------------------------------------
def mu_fric(v):
    return math.tanh(v / VEPS) * (MU_K + (MU_S - MU_K) * math.exp(-CF * abs(v))) + MU_K * v


def _rk4_scalar(shape, JO):
    """Pure-Python RK4; shape(theta) -> (R, dR/dtheta). Returns x at t_k (96,)."""
    atan2, sin, cos, tanh, exp = math.atan2, math.sin, math.cos, math.tanh, math.exp
    dmu = MU_S - MU_K

    def wdot_v(th, w):
        R, Rp = shape(th)
        psi = atan2(R, Rp)
        sp, cp = sin(psi), cos(psi)
        v = -R * sp * w
        mu = tanh(v / VEPS) * (MU_K + dmu * exp(-CF * abs(v))) + MU_K * v
        Rs = R * sp
        return -FV * R * (cp - mu * sp) / (JO + MPLAT * Rs * Rs), v

    th, w, x = THETA0, 0.0, 0.0
    out = []
    h2, h6 = 0.5 * H, H / 6.0
    for n in range(NSTEP):
        a1, v1 = wdot_v(th, w)
        a2, v2 = wdot_v(th + h2 * w, w + h2 * a1)
        w2 = w + h2 * a1
        a3, v3 = wdot_v(th + h2 * w2, w + h2 * a2)
        w3 = w + h2 * a2
        a4, v4 = wdot_v(th + H * w3, w + H * a3)
        w4 = w + H * a3
        th += h6 * (w + 2 * w2 + 2 * w3 + w4)
        w += h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        x += h6 * (v1 + 2 * v2 + 2 * v3 + v4)
        if (n + 1) % OUT_EVERY == 0:
            out.append(x)
    return np.array(out)


def shape_true(th):
    R = R0_TRUE * math.exp(-A_TRUE * math.cos(th))
    return R, R * A_TRUE * math.sin(th)


J_O_TRUE = JFAC * R0_TRUE**4 * TWO_PI * i0(4 * A_TRUE)   # exact: int exp(-4a cos) = 2 pi I0(4a)


def sim_true():
    return _rk4_scalar(shape_true, J_O_TRUE)


def sim_scalar(p):
    """Forward sim for spline parameters p (16,), pure Python floats."""
    p = np.asarray(p, float)
    C = (LFLAT @ p).reshape(NK, 4).tolist()
    JO = J_O_of_p(p)
    exp = math.exp

    def shape(th):
        u = th % TWO_PI
        i = int(u / HK)
        if i > NK - 1:
            i = NK - 1
        s = u - i * HK
        c0, c1, c2, c3 = C[i]
        R = exp(c0 + s * (c1 + s * (c2 + s * c3)))
        return R, R * (c1 + s * (2.0 * c2 + 3.0 * s * c3))

    return _rk4_scalar(shape, JO)


def sim_batch(P):
    """Numpy forward sim, vectorised over a batch of parameter vectors P (B,16) -> (B,96)."""
    P = np.atleast_2d(np.asarray(P, float))
    B = P.shape[0]
    C = (P @ LFLAT.T).reshape(B, NK, 4)
    JO = JFAC * (np.exp(4.0 * (P @ EGL.T)) @ GL_W)
    ar = np.arange(B)
    dmu = MU_S - MU_K

    def wdot_v(th, w):
        u = np.mod(th, TWO_PI)
        i = (u / HK).astype(np.intp)
        np.minimum(i, NK - 1, out=i)
        s = u - i * HK
        c = C[ar, i]                                   # B x 4
        c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]
        R = np.exp(c[:, 0] + s * (c1 + s * (c2 + s * c3)))
        Rp = R * (c1 + s * (2.0 * c2 + 3.0 * s * c3))
        psi = np.arctan2(R, Rp)
        sp, cp = np.sin(psi), np.cos(psi)
        Rs = R * sp
        v = -Rs * w
        mu = np.tanh(v / VEPS) * (MU_K + dmu * np.exp(-CF * np.abs(v))) + MU_K * v
        return -FV * R * (cp - mu * sp) / (JO + MPLAT * Rs * Rs), v

    th = np.full(B, THETA0)
    w = np.zeros(B)
    x = np.zeros(B)
    out = np.empty((B, NOUT))
    h2, h6 = 0.5 * H, H / 6.0
    for n in range(NSTEP):
        a1, v1 = wdot_v(th, w)
        w2 = w + h2 * a1
        a2, v2 = wdot_v(th + h2 * w, w2)
        w3 = w + h2 * a2
        a3, v3 = wdot_v(th + h2 * w2, w3)
        w4 = w + H * a3
        a4, v4 = wdot_v(th + H * w3, w4)
        th = th + h6 * (w + 2 * w2 + 2 * w3 + w4)
        w = w + h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        x = x + h6 * (v1 + 2 * v2 + 2 * v3 + v4)
        if (n + 1) % OUT_EVERY == 0:
            out[:, (n + 1) // OUT_EVERY - 1] = x
    return out


X_TRUE = sim_true()


def rms_of(x):
    return float(np.sqrt(np.mean((np.asarray(x) - X_TRUE) ** 2)))


def check_solution(p):
    g = constraints_np(np.asarray(p, float))
    return {
        "R_min": float(np.exp(EC0 @ p).min()), "R_max": float(np.exp(EC0 @ p).max()),
        "convex_min": float(g[2 * NCHECK:].min()),
        "bounds_ok": bool(g[:2 * NCHECK].min() >= -1e-9),
        "convex_ok": bool(g[2 * NCHECK:].min() >= -1e-9),
    }


# ----------------------------------------------------------------------------
# timing helpers
# ----------------------------------------------------------------------------
def tmed(fn, reps, min_time=0.0):
    """Median wall time of fn() over >= reps calls (and >= min_time seconds in total)."""
    ts = []
    t_all = time.perf_counter()
    while len(ts) < reps or (time.perf_counter() - t_all) < min_time:
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
        if len(ts) >= 200:
            break
    return statistics.median(ts)


class TargetReached(Exception):
    pass


class Tracker:
    """Counts sims, records the first time/point with RMS < target; optionally stops there."""

    def __init__(self, stop=False):
        self.stop = stop
        self.t0 = time.perf_counter()
        self.nfev = 0
        self.t_target = None
        self.nfev_target = None
        self.it_target = None
        self.p_target = None

    def note(self, p, rms, it=None):
        if self.t_target is None and rms < TARGET_RMS:
            self.t_target = time.perf_counter() - self.t0
            self.nfev_target = self.nfev
            self.it_target = it
            self.p_target = np.array(p, float)
            return self.stop
        return False


def repeat_runs(run, reps):
    """1 run to the optimizer's own termination + (reps-1) runs stopped at the target
    (same deterministic path).  If the target is never reached all reps run to the end."""
    full = run(False)
    runs = [full]
    for _ in range(reps - 1):
        runs.append(run(full["t_target"] is not None))
    return full, runs


# ----------------------------------------------------------------------------
# SciPy anchors
# ----------------------------------------------------------------------------
def _batched_workers(tr):
    def workers(fun, it):   # scipy calls workers(fun, iterable of x) for the FD columns: one numpy batch
        X = np.array(list(it))
        Y = sim_batch(X) - X_TRUE
        tr.nfev += len(X)
        return list(Y)
    return workers


def _sim1(kind):
    return sim_scalar if kind == "scalar" else (lambda p: sim_batch(p[None, :])[0])


def run_lsq(kind, stop=False, x0=None, **kw):
    tr = Tracker(stop)
    sim1 = _sim1(kind)

    def fun(p):
        r = sim1(p) - X_TRUE
        tr.nfev += 1
        if tr.note(p, float(np.sqrt(np.mean(r * r)))):
            raise TargetReached
        return r

    opts = dict(jac="2-point", bounds=(PLO, PHI), method="trf")
    opts.update(kw)
    if kind == "numpy":
        opts["workers"] = _batched_workers(tr)
    x0 = P0.copy() if x0 is None else np.asarray(x0, float)
    tr.t0 = time.perf_counter()
    try:
        res = least_squares(fun, x0, **opts)
    except TargetReached:
        return {"t_total": None, "t_target": tr.t_target, "stopped_at_target": True}
    t = time.perf_counter() - tr.t0
    return {"t_total": t, "t_target": tr.t_target, "p": res.x, "p_target": tr.p_target,
            "nfev_sim": tr.nfev, "nfev_sim_target": tr.nfev_target, "njev": int(res.njev),
            "nfev": int(res.nfev), "status": int(res.status), "message": res.message}


def run_slsqp(kind, stop=False, ftol=1e-14, maxiter=500):
    tr = Tracker(stop)
    sim1 = _sim1(kind)

    def f(p):
        r = sim1(p) - X_TRUE
        tr.nfev += 1
        if tr.note(p, float(np.sqrt(np.mean(r * r)))):
            raise TargetReached
        return 0.5 * float(r @ r)

    opts = {"ftol": ftol, "maxiter": maxiter}
    if kind == "numpy":
        def workers(fun, it):
            X = np.array(list(it))
            Y = sim_batch(X) - X_TRUE
            tr.nfev += len(X)
            return [0.5 * float(y @ y) for y in Y]
        opts["workers"] = workers
    tr.t0 = time.perf_counter()
    try:
        res = minimize(f, P0.copy(), method="SLSQP", bounds=[(PLO, PHI)] * NK,
                       constraints=[{"type": "ineq", "fun": constraints_np}], options=opts)
    except TargetReached:
        return {"t_total": None, "t_target": tr.t_target, "stopped_at_target": True}
    t = time.perf_counter() - tr.t0
    return {"t_total": t, "t_target": tr.t_target, "p": res.x, "p_target": tr.p_target,
            "nfev_sim": tr.nfev, "nfev_sim_target": tr.nfev_target, "nit": int(res.nit),
            "njev": int(res.njev), "status": int(res.status), "message": res.message}


# ----------------------------------------------------------------------------
# CasADi anchors
# ----------------------------------------------------------------------------
def casadi_parts(ca):
    """Symbolic building blocks shared by the CasADi variants (same arithmetic as sim_scalar)."""
    def shape_sym(th, C):
        # C: 16x4 symbolic piece coefficients; piece selected with an indicator dot product
        u = th - TWO_PI * ca.floor(th / TWO_PI)
        fi = ca.fmin(ca.floor(u / HK), NK - 1)
        s = u - fi * HK
        ind = ca.vertcat(*[fi == j for j in range(NK)])
        c = ca.mtimes(ind.T, C)
        c0, c1, c2, c3 = c[0], c[1], c[2], c[3]
        R = ca.exp(c0 + s * (c1 + s * (c2 + s * c3)))
        return R, R * (c1 + s * (2.0 * c2 + 3.0 * s * c3))

    def rhs(th, w, C, JO):
        R, Rp = shape_sym(th, C)
        psi = ca.atan2(R, Rp)
        sp, cp = ca.sin(psi), ca.cos(psi)
        Rs = R * sp
        v = -Rs * w
        mu = ca.tanh(v / VEPS) * (MU_K + (MU_S - MU_K) * ca.exp(-CF * ca.fabs(v))) + MU_K * v
        return -FV * R * (cp - mu * sp) / (JO + MPLAT * Rs * Rs), v

    def rk4_step(th, w, x, C, JO):
        h2, h6 = 0.5 * H, H / 6.0
        a1, v1 = rhs(th, w, C, JO)
        w2 = w + h2 * a1
        a2, v2 = rhs(th + h2 * w, w2, C, JO)
        w3 = w + h2 * a2
        a3, v3 = rhs(th + h2 * w2, w3, C, JO)
        w4 = w + H * a3
        a4, v4 = rhs(th + H * w3, w4, C, JO)
        return (th + h6 * (w + 2 * w2 + 2 * w3 + w4),
                w + h6 * (a1 + 2 * a2 + 2 * a3 + a4),
                x + h6 * (v1 + 2 * v2 + 2 * v3 + v4))

    def coef_and_JO(p):
        C = ca.reshape(ca.mtimes(ca.DM(LFLAT), p), 4, NK).T      # 16x4
        JO = JFAC * ca.dot(ca.DM(GL_W), ca.exp(4.0 * ca.mtimes(ca.DM(EGL), p)))
        return C, JO

    def constraints_sym(p):
        S = ca.mtimes(ca.DM(EC0), p)
        S1 = ca.mtimes(ca.DM(EC1), p)
        S2 = ca.mtimes(ca.DM(EC2), p)
        R = ca.exp(S)
        R1 = R * S1
        R2 = R * (S2 + S1 * S1)
        return ca.vertcat(R - RMIN, RMAX - R, R * R + 2 * R1 * R1 - R * R2)

    return rhs, rk4_step, coef_and_JO, constraints_sym


def build_casadi_sim(ca, variant):
    """(p_sym, x_expr 96x1) for 'SX' (fully unrolled SX graph), 'MX' (SX block of 10 RK4
    steps + mapaccum over 96 samples) or 'INT' (casadi integrator plugin 'rk', fixed RK4)."""
    rhs, rk4_step, coef_and_JO, _ = casadi_parts(ca)
    if variant == "SX":
        p = ca.SX.sym("p", NK)
        C, JO = coef_and_JO(p)
        th, w, x = ca.SX(THETA0), ca.SX(0), ca.SX(0)
        xs = []
        for n in range(NSTEP):
            th, w, x = rk4_step(th, w, x, C, JO)
            if (n + 1) % OUT_EVERY == 0:
                xs.append(x)
        return p, ca.vertcat(*xs)
    if variant == "MX":
        z = ca.SX.sym("z", 3)
        Cs = ca.SX.sym("C", NK, 4)
        JOs = ca.SX.sym("JO")
        th, w, x = z[0], z[1], z[2]
        for _ in range(OUT_EVERY):
            th, w, x = rk4_step(th, w, x, Cs, JOs)
        blk = ca.Function("blk", [z, Cs, JOs], [ca.vertcat(th, w, x)])
        acc = blk.mapaccum("acc", NOUT)
        p = ca.MX.sym("p", NK)
        C, JO = coef_and_JO(p)
        Z = acc(ca.DM([THETA0, 0, 0]), C, JO)          # 3 x 96; C, JO broadcast
        return p, Z[2, :].T
    if variant == "INT":
        z = ca.SX.sym("z", 3)
        par = ca.SX.sym("par", NK * 4 + 1)
        Cs = ca.reshape(par[:NK * 4], 4, NK).T
        a, v = rhs(z[0], z[1], Cs, par[NK * 4])
        dae = {"x": z, "p": par, "ode": ca.vertcat(z[1], a, v)}
        tgrid = [k / 120.0 for k in range(1, NOUT + 1)]
        I = ca.integrator("I", "rk", dae, 0.0, tgrid,
                          {"number_of_finite_elements": NSTEP, "simplify": True})
        p = ca.MX.sym("p", NK)
        C, JO = coef_and_JO(p)
        res = I(x0=ca.DM([THETA0, 0, 0]), p=ca.vertcat(ca.reshape(C.T, NK * 4, 1), JO))
        return p, res["xf"][2, :].T
    raise ValueError(variant)


def run_casadi(results, reps, args, record):
    """CasADi variants; runs with cwd = a temp dir because nlpsol's jit drops a .c copy in cwd."""
    import tempfile
    jit_dir = tempfile.mkdtemp(prefix="ks2_casadi_jit_")      # keep generated C / .so out of the repo
    results["meta"]["jit_dir"] = jit_dir
    cwd = os.getcwd()
    os.chdir(jit_dir)
    try:
        return _run_casadi(results, reps, args, record, jit_dir)
    finally:
        os.chdir(cwd)


def _run_casadi(results, reps, args, record, jit_dir):
    import casadi as ca
    results["meta"]["casadi"] = ca.__version__
    _, _, _, constraints_sym = casadi_parts(ca)
    fw = results["forward"]
    xt = ca.DM(X_TRUE)
    base = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}
    jit_opts = {"jit": True, "compiler": "shell", "jit_cleanup": True,
                "jit_options": {"flags": ["-O2"], "verbose": False, "directory": jit_dir + os.sep}}
    LB = {"ipopt.hessian_approximation": "limited-memory"}
    AD = {"ipopt.mu_strategy": "adaptive"}
    plan = [
        ("SX", False, [("exact", {}, False), ("lbfgs", LB, False), ("gn", {}, True), ("gn_adaptive", AD, True)]),
        ("MX", False, [("exact", {}, False), ("exact_adaptive", AD, False), ("lbfgs", LB, False),
                       ("gn", {}, True), ("gn_adaptive", AD, True)]),
        ("INT", False, [("lbfgs", LB, False), ("gn_adaptive", AD, True)]),
    ]
    if not args.no_jit:
        plan.append(("MX", True, [("gn_adaptive", AD, True)]))
    if args.only:
        plan = [(v, j, [m for m in ms if f"ca_{v}{'_jit' if j else ''}_ipopt_{m[0]}" == args.only])
                for v, j, ms in plan]
        plan = [x for x in plan if x[2]]
    best_p = None
    for var, jit, modes in plan:
        tag = var + ("_jit" if jit else "")
        t0 = time.perf_counter()
        p, xexpr = build_casadi_sim(ca, var)
        t_graph = time.perf_counter() - t0
        fo = dict(jit_opts) if jit else {}
        t0 = time.perf_counter()
        F = ca.Function("F_" + tag, [p], [xexpr], fo)
        F(P0)
        t_F = time.perf_counter() - t0
        Jr = ca.jacobian(xexpr, p)
        t0 = time.perf_counter()
        Jx = ca.Function("J_" + tag, [p], [Jr], fo)
        Jx(P0)
        t_J = time.perf_counter() - t0
        xv = np.array(F(P0)).ravel()
        dev = float(np.abs(xv - sim_scalar(P0)).max())
        meta = results["meta"].setdefault("casadi_build", {})
        meta[tag] = {"graph_build_s": t_graph, "F_create_s": t_F, "J_create_s": t_J,
                     "max_abs_diff_vs_python_sim": dev}
        if var == "MX" and not jit:
            results["meta"]["jac_p0_casadi_AD"] = np.array(Jx(P0)).tolist()   # 96x16, dx_k/dp_j at p0
        if var == "SX":
            meta[tag]["n_nodes_F"] = int(F.n_nodes())
            if args.sx_jit:      # jit of the fully unrolled SX forward sim alone (gcc -O0; -O1 takes >13 min)
                o0 = dict(jit_opts, jit_options=dict(jit_opts["jit_options"], flags=["-O0"]))
                t0 = time.perf_counter()
                Fj = ca.Function("F_SX_jitO0", [p], [xexpr], o0)
                Fj(P0)
                meta[tag]["jit_O0_F_compile_s"] = time.perf_counter() - t0
                fw["casadi_SX_jitO0_sim"] = tmed(lambda: Fj(P0), 3, 1.0)
                print(f"CasADi SX jit -O0 of F: compile {meta[tag]['jit_O0_F_compile_s']:.1f} s, "
                      f"sim {fw['casadi_SX_jitO0_sim']*1e3:.2f} ms", flush=True)
        fw[f"casadi_{tag}_sim"] = tmed(lambda: F(P0), 3, 1.0)
        fw[f"casadi_{tag}_jacobian_AD"] = tmed(lambda: Jx(P0), 3, 1.0)
        print(f"CasADi {tag}: graph {t_graph:.2f} s, F {t_F:.2f} s, J {t_J:.2f} s, |x-x_py|max={dev:.1e}, "
              f"sim {fw[f'casadi_{tag}_sim']*1e3:.2f} ms, jac {fw[f'casadi_{tag}_jacobian_AD']*1e3:.2f} ms",
              flush=True)
        r = xexpr - xt
        g = constraints_sym(p)
        nlp = {"x": p, "f": 0.5 * ca.dot(r, r), "g": g}
        ng = g.shape[0]
        for mode, mopts, gn in modes:
            name = f"ca_{tag}_ipopt_{mode}"
            try:
                holder = {"tr": Tracker(), "it": -1}
                t0 = time.perf_counter()
                opts = dict(base)
                opts.update(mopts)
                if jit:
                    opts.update(jit_opts)
                if gn:   # Gauss-Newton: Hessian of Lagrangian = lam_f J^T J + exact constraint Hessians
                    T = type(p)
                    lam_f, lam_g = T.sym("lam_f"), T.sym("lam_g", ng)
                    Hgn = lam_f * ca.mtimes(Jr.T, Jr) + ca.hessian(ca.dot(lam_g, g), p)[0]
                    opts["hess_lag"] = ca.Function("hgn", [p, T.sym("pp", 0, 1), lam_f, lam_g],
                                                   [ca.triu(Hgn)], fo)
                holder["cb"] = make_callback(ca, holder, NK, ng, NOUT)   # keep a reference (else GC'd)
                opts["iteration_callback"] = holder["cb"]
                S = ca.nlpsol("S", "ipopt", nlp, opts)
                t_init = time.perf_counter() - t0

                def run(stop):
                    holder["tr"] = tr = Tracker(stop)
                    holder["it"] = -1   # IPOPT iteration 0 -> 0
                    tr.t0 = time.perf_counter()
                    sol = S(x0=P0, lbx=PLO, ubx=PHI, lbg=0, ubg=ca.inf)
                    t = time.perf_counter() - tr.t0
                    st = S.stats()
                    if stop and tr.t_target is not None:
                        return {"t_total": None, "t_target": tr.t_target, "stopped_at_target": True}
                    pf = np.array(sol["x"]).ravel()
                    return {"t_total": t, "t_target": tr.t_target, "p": pf, "p_target": tr.p_target,
                            "iter": int(st["iter_count"]), "iter_target": tr.it_target,
                            "return_status": st["return_status"],
                            "n_f": int(st.get("n_call_nlp_f", 0)), "n_grad_f": int(st.get("n_call_nlp_grad_f", 0)),
                            "n_jac_g": int(st.get("n_call_nlp_jac_g", 0)),
                            "n_hess_l": int(st.get("n_call_nlp_hess_l", 0)),
                            "t_wall_f": float(st.get("t_wall_nlp_f", 0)),
                            "t_wall_grad_f": float(st.get("t_wall_nlp_grad_f", 0)),
                            "t_wall_hess_l": float(st.get("t_wall_nlp_hess_l", 0))}

                full, runs = repeat_runs(run, reps)
                record(name, full, runs, {"graph_build_s": t_graph, "nlpsol_init_s": t_init,
                                          "build_s": t_graph + t_init})
                if mode == "gn_adaptive" and var == "MX" and not jit:
                    best_p = (S, Jx)
            except Exception as e:  # report the failure and keep going
                print(f"  {name}: FAILED {type(e).__name__}: {e}", flush=True)
                results["anchors"][name] = {"failed": f"{type(e).__name__}: {e}"}
    return best_p


def best_reachable(results, ca_handles, quick):
    """Tight IPOPT-GN solve, polished by TRF with the exact (AD) Jacobian; random restarts."""
    import casadi as ca
    S, Jx = ca_handles
    out = {}
    jac = lambda q: np.array(Jx(q))
    fun = lambda q: sim_scalar(q) - X_TRUE

    def solve_from(x0):
        sol = S(x0=x0, lbx=PLO, ubx=PHI, lbg=0, ubg=ca.inf)
        pf = np.array(sol["x"]).ravel()
        res = least_squares(fun, pf, jac=jac, bounds=(PLO, PHI), ftol=1e-15, xtol=1e-15, gtol=1e-15,
                            max_nfev=300)
        return pf, res.x

    pf, pp = solve_from(P0)
    sv = np.linalg.svd(jac(pp), compute_uv=False)
    out.update({"rms_ipopt_gn_mm": rms_of(sim_scalar(pf)) * 1e3, "rms_polished_mm": rms_of(sim_scalar(pp)) * 1e3,
                "p": list(map(float, pp)), **check_solution(pp),
                "jac_singular_values": list(map(float, sv)),
                "jac_numerical_rank(sv>1e-10*sv0)": int((sv > 1e-10 * sv[0]).sum())})
    rng = np.random.default_rng(0)
    ms = []
    for _ in range(0 if quick else 6):
        x0 = np.clip(P0 + rng.normal(0, 0.15, NK), PLO + 1e-3, PHI - 1e-3)
        a, b = solve_from(x0)
        ms.append({"rms_ipopt_gn_mm": rms_of(sim_scalar(a)) * 1e3, "rms_polished_mm": rms_of(sim_scalar(b)) * 1e3,
                   "max_abs_dp_vs_best": float(np.abs(b - pp).max()), **check_solution(b)})
    out["restarts_sigma0.15"] = ms
    results["best"] = out
    print(f"best: IPOPT-GN {out['rms_ipopt_gn_mm']:.6f} mm -> polished {out['rms_polished_mm']:.6f} mm, "
          f"Jacobian rank {out['jac_numerical_rank(sv>1e-10*sv0)']}/16, sv={np.array2string(sv, precision=2)}")
    for m in ms:
        print(f"  restart: {m['rms_ipopt_gn_mm']:.6f} -> {m['rms_polished_mm']:.6f} mm, max|dp|={m['max_abs_dp_vs_best']:.3f}"
              f" convex_ok={m['convex_ok']}")


# ----------------------------------------------------------------------------
def fmt(v, nd=3):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}g}" if (abs(v) < 1e-2 or abs(v) >= 1e4) else f"{v:.2f}"
    return str(v)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="1 rep, no restarts, skip x_scale variant")
    ap.add_argument("--no-jit", action="store_true", help="skip the CasADi MX jit variant")
    ap.add_argument("--sx-jit", action="store_true", help="also jit-compile the unrolled SX sim (gcc -O0, ~80 s)")
    ap.add_argument("--no-casadi", action="store_true")
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--out", default=None, help="results JSON path (default: recover_ks2_results.json here)")
    ap.add_argument("--only", default=None, help="run just this CasADi anchor, e.g. ca_MX_ipopt_gn_adaptive")
    args = ap.parse_args()
    reps = 1 if args.quick else args.reps
    results = {"meta": {
        "python": sys.version.split()[0], "numpy": np.__version__, "scipy": scipy.__version__,
        "machine": platform.platform(), "cpus": os.cpu_count(), "reps": reps,
        "target_rms_m": TARGET_RMS, "J_O_true_exact": J_O_TRUE,
        "J_O_true_GL64": JFAC * float(GL_W @ (R0_TRUE * np.exp(-A_TRUE * np.cos(GL_THETA))) ** 4),
        "J_O_p0": J_O_of_p(P0),
        "x_true": list(map(float, X_TRUE)),
        "rms_initial_guess_mm": rms_of(sim_scalar(P0)) * 1e3,
        "p0": list(map(float, P0)),
        "x_p0": list(map(float, sim_scalar(P0))),        # forward-sim parity check for other implementations
    }, "forward": {}, "anchors": {}}
    print(f"x_true: x(1/120)={X_TRUE[0]:.6e}  min={X_TRUE.min():.6f}  x(0.8)={X_TRUE[-1]:.6f}  "
          f"J_O_true={J_O_TRUE:.6e}  J_O(p0)={J_O_of_p(P0):.6e}")
    print(f"initial guess RMS = {results['meta']['rms_initial_guess_mm']:.3f} mm")

    # ------------------------------------------------------------------ forward / Jacobian timings
    from scipy.optimize._numdiff import approx_derivative
    fw = results["forward"]
    fw["python_scalar_sim"] = tmed(lambda: sim_scalar(P0), 5, 1.0)
    fw["python_scalar_fd_jacobian(17 sims)"] = tmed(
        lambda: approx_derivative(lambda p: sim_scalar(p) - X_TRUE, P0, method="2-point"), 3, 1.0)
    fw["numpy_batch_sim_B1"] = tmed(lambda: sim_batch(P0[None, :]), 3, 1.0)
    fw["numpy_batch_fd_jacobian(1+16 batched)"] = tmed(lambda: approx_derivative(
        lambda p: sim_batch(p[None, :])[0] - X_TRUE, P0, method="2-point",
        workers=_batched_workers(Tracker())), 3, 1.0)
    results["meta"]["max_abs_diff_numpy_batch_vs_scalar"] = float(
        np.abs(sim_batch(P0[None, :])[0] - sim_scalar(P0)).max())
    for k, v in fw.items():
        print(f"  {k:45s} {v*1e3:9.2f} ms", flush=True)

    anchors = results["anchors"]

    def record(name, full, runs, extra=None):
        tt = [r["t_target"] for r in runs]
        rec = {"runs": len(runs),
               "t_target_median_s": statistics.median(tt) if all(t is not None for t in tt) else None,
               "t_target_all_s": tt,
               "t_total_median_s": statistics.median(r["t_total"] for r in runs if r["t_total"] is not None),
               "t_total_all_s": [r["t_total"] for r in runs if r["t_total"] is not None],
               "final_rms_mm": rms_of(sim_scalar(full["p"])) * 1e3,
               "p_final": list(map(float, full["p"]))}
        for k, v in full.items():
            if k not in ("t_total", "t_target", "p", "p_target"):
                rec[k] = v.item() if isinstance(v, np.generic) else v
        rec.update(check_solution(full["p"]))
        if full.get("p_target") is not None:
            ct = check_solution(full["p_target"])
            rec["bounds_ok_at_target"], rec["convex_ok_at_target"] = ct["bounds_ok"], ct["convex_ok"]
        if extra:
            rec.update(extra)
        anchors[name] = rec
        keys = ("nfev_sim_target", "nfev_sim", "njev", "nit", "iter_target", "iter", "return_status",
                "n_f", "n_grad_f", "n_hess_l")
        print(f"  {name:30s} t_target={fmt(rec['t_target_median_s'])} s  t_total={fmt(rec['t_total_median_s'])} s  "
              f"rms={rec['final_rms_mm']:.5f} mm  bnd={rec['bounds_ok']} cvx={rec['convex_ok']}  "
              f"{ {k: rec[k] for k in keys if k in rec} }", flush=True)

    if args.only:
        args.no_scipy = True
    if not args.no_scipy:
        print("SciPy least_squares (trf, bounds on p, default 2-point FD):", flush=True)
        record("lsq_trf_python", *repeat_runs(lambda s: run_lsq("scalar", s), reps))
        record("lsq_trf_numpy_batched", *repeat_runs(lambda s: run_lsq("numpy", s), reps))
        if not args.quick:
            record("lsq_trf_xscale_jac_python", *repeat_runs(lambda s: run_lsq("scalar", s, x_scale="jac"), reps))
        print("SciPy SLSQP (bounds + 768 inequality constraints, FD gradients, ftol=1e-14):", flush=True)
        record("slsqp_python", *repeat_runs(lambda s: run_slsqp("scalar", s), reps))
        record("slsqp_numpy_batched", *repeat_runs(lambda s: run_slsqp("numpy", s), reps))

    if not args.no_casadi:
        h = run_casadi(results, reps, args, record)
        if h is not None and not args.only:
            best_reachable(results, h, args.quick)

    # ------------------------------------------------------------------ table
    print(f"\n==== recover_ks2 anchors: medians over {reps} run(s); target RMS < {TARGET_RMS*1e3} mm ====")
    hdr = f"{'anchor':32s} {'build_s':>8s} {'t_target':>9s} {'t_total':>8s} {'rms_mm':>9s} {'evals to target/total':>26s} {'bnd':>3s} {'cvx':>3s}"
    print(hdr)
    for name, r in anchors.items():
        if "failed" in r:
            print(f"{name:32s} FAILED: {r['failed'][:80]}")
            continue
        if "iter" in r:
            ev = f"it {r.get('iter_target') or '-'}/{r['iter']} (f{r['n_f']},g{r['n_grad_f']},H{r['n_hess_l']})"
        else:
            ev = f"sims {r.get('nfev_sim_target') or '-'}/{r['nfev_sim']}" + (f" it{r['nit']}" if "nit" in r else f" J{r['njev']}")
        print(f"{name:32s} {fmt(r.get('build_s')):>8s} {fmt(r['t_target_median_s']):>9s} "
              f"{fmt(r['t_total_median_s']):>8s} {r['final_rms_mm']:9.5f} {ev:>26s} "
              f"{'ok' if r['bounds_ok'] else 'NO':>3s} {'ok' if r['convex_ok'] else 'NO':>3s}")
    print("\nforward sim / full 16-column Jacobian (median):")
    for k, v in results["forward"].items():
        print(f"  {k:45s} {v*1e3:9.3f} ms")
    out = args.out or os.path.join(os.path.dirname(os.path.abspath(__file__)), "recover_ks2_results.json")
    with open(out, "w") as fh:
        json.dump(results, fh, indent=1, default=lambda o: o.item() if isinstance(o, np.generic) else str(o))
    print("wrote", out)
    jd = results["meta"].get("jit_dir")
    if jd and os.path.isdir(jd) and os.path.basename(jd).startswith("ks2_casadi_jit_"):
        import shutil
        shutil.rmtree(jd, ignore_errors=True)


if __name__ == "__main__":
    main()
