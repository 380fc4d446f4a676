#!/usr/bin/env python3
"""CasADi + IPOPT anchor for kinshape's recovery problems.

Solves recovery problems given as JSON files (written by `cargo bench --bench
recovery`, tests/common/recovery.rs's anchor_json) with the fastest
non-compiled CasADi + IPOPT formulation, so the bench can print kinshape's time
beside an independent solver's, measured in the same run.

A problem file's fields (SI units, angles in rad): name; periodic (true);
knots (ln R's knots, evenly over one turn); theta0, omega0 (the release);
dt (the RK4 step); channel (x, v, a, theta, omega or theta_ddot); times, values (the target,
noise included); truth_values (the noise-free target, optional); truth
({formula, from, to}, optional: only for the check of the forward model);
p0 (the start, ln R at the knots); constraints ({r_min, r_max, convex,
convexity_margin, samples}); plate ({density, thickness}); quadrature_points
(Gauss-Legendre points per knot interval for J_O); rig ({fv, platform_mass,
friction: {mu_s, mu_k, c_f, eps}}); rms_tolerance; check ({values_at_p0,
j_o_at_p0}: kinshape's own run at p0, optional).

Derived from recover_ks2.py, the CasADi + IPOPT anchor of the recover_ks2
benchmark (docs/benchmark_recover_ks2.md), generalised from its hard-coded
constants (16 knots, release at 4.9, an x target, the KS2 truth) to any
periodic platform-rig problem: the knots, release angle, run, output times,
channel (x, v, a, theta, omega or theta_ddot), target values, start point, shape constraints,
plate, quadrature, rig and tolerance all come from the file.

Physics: the paper-literal platform model of "Two-Dimensional Kinetic Shape
Dynamics" (Section 4): psi = atan2(R, R'), J = J_O + m_plat (R sin psi)^2,
w' = -Fv R [cos psi - mu(v) sin psi] / J, v = -R sin psi w, x' = v, with the
smoothed friction law mu(v) = tanh(v/eps) [mu_k + (mu_s - mu_k) e^(-C_f|v|)]
+ mu_k v; classic RK4 at a fixed step from rest (or omega0) at theta0.
Shape: R = exp(S), S the periodic interpolating cubic spline through ln R at
evenly spaced knots; J_O = rho t / 4 int R^4 by Gauss-Legendre per knot
interval.  Constraints at evenly spaced angles: r_min <= R <= r_max and
R^2 + 2R'^2 - R R'' >= margin R^2; bounds ln r_min <= p <= ln r_max.

Formulation (recover_ks2.py's ca_MX_ipopt_gn_adaptive): an MX graph whose
RK4 block between two outputs is an SX function run by mapaccum; IPOPT with a
Gauss-Newton Hessian of the Lagrangian (lam_f J^T J plus the constraints'
exact Hessians) and the adaptive barrier strategy; an iteration callback stops
IPOPT at the first iterate whose RMS error is under the tolerance.

Usage:  recover.py [--reps N] [--full] [--out RESULTS.json] PROBLEM.json ...
Prints one line per problem: the median time to the target over N solves,
IPOPT's iterations to the target and the final RMS error.  With --full the
first solve runs to IPOPT's own termination (its final RMS is reported), the
others stop at the target, as recover_ks2.py does.
"""
import argparse
import json
import math
import statistics
import sys
import time

import numpy as np

from ipopt_callback import make_callback

TWO_PI = 2.0 * math.pi
CHANNELS = ("x", "v", "a", "theta", "omega", "theta_ddot")


class InputError(Exception):
    """A problem file that this anchor cannot solve: names the file and field."""


# ----------------------------------------------------------------------------
# The problem, from its JSON file
# ----------------------------------------------------------------------------
class Problem:
    """A recovery problem: constants, the spline's linear maps, the target."""

    def __init__(self, path):
        self.path = path
        with open(path) as fh:
            d = json.load(fh)
        self.raw = d
        self.name = d.get("name", path)
        get = lambda key: self._field(d, key)
        if not get("periodic"):
            raise InputError(f"{path}: periodic: expected true (this anchor solves closed shapes)")
        self.knots = np.asarray(get("knots"), float)
        self.nk = nk = len(self.knots)
        self.hk = TWO_PI / nk
        if nk < 3 or np.abs(np.diff(self.knots) - self.hk).max() > 1e-9:
            raise InputError(f"{path}: knots: expected >= 3 evenly spaced knots over one turn")
        self.k0 = float(self.knots[0])
        self.theta0 = float(get("theta0"))
        self.omega0 = float(d.get("omega0", 0.0))
        self.dt = float(get("dt"))
        self.channel = get("channel")
        if self.channel not in CHANNELS:
            raise InputError(f"{path}: channel: expected one of {', '.join(CHANNELS)}, got {self.channel!r}")
        self.times = np.asarray(get("times"), float)
        self.values = np.asarray(get("values"), float)
        if len(self.values) != len(self.times) or len(self.times) < 2:
            raise InputError(f"{path}: values: expected one value per time (at least 2)")
        self.truth_values = np.asarray(d.get("truth_values", self.values), float)
        self.p0 = np.asarray(get("p0"), float)
        if len(self.p0) != nk:
            raise InputError(f"{path}: p0: expected {nk} values (one per knot)")
        self._steps()
        c = get("constraints")
        self.r_min, self.r_max = c.get("r_min"), c.get("r_max")
        self.convex = bool(c.get("convex", True))
        self.margin = float(c.get("convexity_margin", 0.0))
        self.samples = int(c.get("samples", 256))
        plate = get("plate")
        self.jfac = float(plate["density"]) * float(plate["thickness"]) / 4.0
        self.qpoints = int(get("quadrature_points"))
        rig = get("rig")
        self.fv, self.m_plat = float(rig["fv"]), float(rig["platform_mass"])
        fr = rig["friction"]
        self.mu_s, self.mu_k = float(fr["mu_s"]), float(fr["mu_k"])
        self.c_f, self.eps = float(fr["c_f"]), float(fr["eps"])
        self.tol = float(get("rms_tolerance"))
        self.lmat = self._spline_matrix()
        self.lflat = self.lmat.reshape(nk * 4, nk)
        glx, glw = np.polynomial.legendre.leggauss(self.qpoints)
        gl_theta = (self.knots[:, None] + 0.5 * self.hk * (1 + glx[None, :])).ravel()
        self.gl_w = np.tile(0.5 * self.hk * glw, nk)
        self.egl = self.eval_matrices(gl_theta)[0]
        check = self.k0 + TWO_PI * np.arange(self.samples) / self.samples
        self.ec = self.eval_matrices(check)
        self.plo = math.log(self.r_min) if self.r_min else -np.inf
        self.phi = math.log(self.r_max) if self.r_max else np.inf

    def _field(self, d, key):
        if key not in d:
            raise InputError(f"{self.path}: {key}: missing")
        return d[key]

    def _steps(self):
        """Output times as RK4 step counts: the first after m0 steps, then every m."""
        k = self.times / self.dt
        if np.abs(k - np.round(k)).max() > 1e-6:
            raise InputError(f"{self.path}: times: expected multiples of dt = {self.dt} s")
        k = np.round(k).astype(int)
        gaps = np.diff(k)
        if k[0] < 1 or gaps.min() != gaps.max() or gaps[0] < 1:
            raise InputError(f"{self.path}: times: expected evenly spaced times after t = 0")
        self.m0, self.m, self.nout = int(k[0]), int(gaps[0]), len(k)

    def _spline_matrix(self):
        """Periodic cubic spline (uniform knots) as a linear map p -> piece coefficients:
        on [theta_j, theta_j + h], s = theta - theta_j, S = c0 + c1 s + c2 s^2 + c3 s^3."""
        nk, hk = self.nk, self.hk
        eye = np.eye(nk)
        a = 4 * eye + np.roll(eye, 1, 1) + np.roll(eye, -1, 1)
        d2 = -2 * eye + np.roll(eye, 1, 1) + np.roll(eye, -1, 1)
        mmap = np.linalg.solve(a, 6.0 / hk**2 * d2)
        mnext = np.roll(mmap, -1, 0)
        pnext = np.roll(eye, -1, 0)
        lm = np.zeros((nk, 4, nk))
        lm[:, 0, :] = eye
        lm[:, 1, :] = (pnext - eye) / hk - hk * (2 * mmap + mnext) / 6.0
        lm[:, 2, :] = mmap / 2.0
        lm[:, 3, :] = (mnext - mmap) / (6.0 * hk)
        return lm

    def eval_matrices(self, thetas):
        """Matrices E0, E1, E2 (n x knots): S, S', S'' at fixed angles = E @ p."""
        u = np.mod(np.asarray(thetas) - self.k0, TWO_PI)
        i = np.minimum((u / self.hk).astype(int), self.nk - 1)
        s = (u - i * self.hk)[:, None]
        li = self.lmat[i]
        e0 = li[:, 0] + s * (li[:, 1] + s * (li[:, 2] + s * li[:, 3]))
        e1 = li[:, 1] + s * (2 * li[:, 2] + 3 * s * li[:, 3])
        e2 = 2 * li[:, 2] + 6 * s * li[:, 3]
        return e0, e1, e2

    def j_o(self, p):
        return self.jfac * float(self.gl_w @ np.exp(4.0 * (self.egl @ p)))

    def constraint_rows(self, s, s1, s2, exp):
        """g >= 0 from S, S', S'' at the constraint angles (numpy or CasADi)."""
        r = exp(s)
        r1 = r * s1
        r2 = r * (s2 + s1 * s1)
        rows = []
        if self.r_min:
            rows.append(r - self.r_min)
        if self.r_max:
            rows.append(self.r_max - r)
        if self.convex:
            rows.append((1.0 - self.margin) * r * r + 2 * r1 * r1 - r * r2)
        return rows

    def constraints_np(self, p):
        rows = self.constraint_rows(*(e @ p for e in self.ec), np.exp)
        return np.concatenate(rows) if rows else np.zeros(0)

    def mu(self, v, tanh, exp, fabs):
        return tanh(v / self.eps) * (self.mu_k + (self.mu_s - self.mu_k) * exp(-self.c_f * fabs(v))) + self.mu_k * v


# ----------------------------------------------------------------------------
# A plain-Python forward simulation: the checks, independent of CasADi
# ----------------------------------------------------------------------------
def simulate(prob, shape, jo):
    """RK4 from (theta0, omega0); shape(theta) -> (R, R'). The channel at the output times."""
    atan2, sin, cos, tanh, exp = math.atan2, math.sin, math.cos, math.tanh, math.exp
    mu = lambda v: prob.mu(v, tanh, exp, abs)

    def wdot_v(th, w):
        r, rp = shape(th)
        psi = atan2(r, rp)
        sp, cp = sin(psi), cos(psi)
        rs = r * sp
        v = -rs * w
        return -prob.fv * r * (cp - mu(v) * sp) / (jo + prob.m_plat * rs * rs), v

    h = prob.dt
    h2, h6 = 0.5 * h, h / 6.0
    th, w, x = prob.theta0, prob.omega0, 0.0
    marks = set(prob.m0 + prob.m * np.arange(prob.nout))
    out = []
    for n in range(1, prob.m0 + prob.m * (prob.nout - 1) + 1):
        a1, v1 = wdot_v(th, w)
        w2 = w + h2 * a1
        a2, v2 = wdot_v(th + h2 * w, w2)
        w3 = w + h2 * a2
        a3, v3 = wdot_v(th + h2 * w2, w3)
        w4 = w + h * a3
        a4, v4 = wdot_v(th + h * w3, w4)
        th += h6 * (w + 2 * w2 + 2 * w3 + w4)
        w += h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        x += h6 * (v1 + 2 * v2 + 2 * v3 + v4)
        if n in marks:
            out.append(channel_at(prob, shape, wdot_v, th, w, x))
    return np.array(out)


def channel_at(prob, shape, wdot_v, th, w, x):
    """The channel at one state. a = (dv/dtheta) w + (dv/dw) w' with dv/dw =
    -R sin psi and dv/dtheta by a central difference (the check's own route;
    the graph differentiates exactly)."""
    if prob.channel in ("x", "theta", "omega"):
        return {"x": x, "theta": th, "omega": w}[prob.channel]
    wdot, v = wdot_v(th, w)
    if prob.channel == "v":
        return v
    if prob.channel == "theta_ddot":
        return wdot
    h = 1e-6
    dv_dth = (wdot_v(th + h, w)[1] - wdot_v(th - h, w)[1]) / (2 * h)
    r, rp = shape(th)
    return dv_dth * w - r * math.sin(math.atan2(r, rp)) * wdot


def spline_shape(prob, p):
    coef = (prob.lflat @ p).reshape(prob.nk, 4).tolist()

    def shape(th):
        u = (th - prob.k0) % TWO_PI
        i = min(int(u / prob.hk), prob.nk - 1)
        s = u - i * prob.hk
        c0, c1, c2, c3 = coef[i]
        r = math.exp(c0 + s * (c1 + s * (c2 + s * c3)))
        return r, r * (c1 + s * (2.0 * c2 + 3.0 * s * c3))

    return shape


def simulate_p(prob, p):
    return simulate(prob, spline_shape(prob, np.asarray(p, float)), prob.j_o(np.asarray(p, float)))


def simulate_truth(prob, ca):
    """The true formula's run: R, R' by CasADi's differentiation of the formula,
    J_O by 512 panels of 8-point Gauss-Legendre over its range."""
    t = prob.raw.get("truth")
    if not t:
        return None
    th = ca.SX.sym("theta")
    names = {"theta": th, "exp": ca.exp, "cos": ca.cos, "sin": ca.sin, "tan": ca.tan,
             "log": ca.log, "ln": ca.log, "sqrt": ca.sqrt, "pi": math.pi, "abs": ca.fabs}
    r = eval(t["formula"].replace("^", "**"), {"__builtins__": {}}, names)  # noqa: S307 (own file)
    f = ca.Function("truth", [th], [r, ca.jacobian(r, th)])

    def shape(a):
        rv, dr = f(a)
        return float(rv), float(dr)

    glx, glw = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(t["from"], t["to"], 513)
    half = 0.5 * np.diff(edges)
    nodes = ((edges[:-1] + edges[1:]) / 2)[:, None] + half[:, None] * glx[None, :]
    radii = np.array([shape(a)[0] for a in nodes.ravel()])
    jo = prob.jfac * float(((half[:, None] * glw[None, :]).ravel()) @ radii**4)
    return simulate(prob, shape, jo)


def rms(a, b):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


# ----------------------------------------------------------------------------
# The CasADi graph and the IPOPT solver
# ----------------------------------------------------------------------------
def build_graph(ca, prob):
    """(p, y): p the MX knot values, y the channel at the output times (MX, nout x 1)."""
    nk, hk = prob.nk, prob.hk
    mu = lambda v: prob.mu(v, ca.tanh, ca.exp, ca.fabs)

    def shape_sym(th, c):
        u = (th - prob.k0) - TWO_PI * ca.floor((th - prob.k0) / TWO_PI)
        fi = ca.fmin(ca.floor(u / hk), nk - 1)
        s = u - fi * hk
        ind = ca.vertcat(*[fi == j for j in range(nk)])
        c = ca.mtimes(ind.T, c)
        c0, c1, c2, c3 = c[0], c[1], c[2], c[3]
        r = ca.exp(c0 + s * (c1 + s * (c2 + s * c3)))
        return r, r * (c1 + s * (2.0 * c2 + 3.0 * s * c3))

    def rhs(th, w, c, jo):
        r, rp = shape_sym(th, c)
        psi = ca.atan2(r, rp)
        sp, cp = ca.sin(psi), ca.cos(psi)
        rs = r * sp
        v = -rs * w
        return -prob.fv * r * (cp - mu(v) * sp) / (jo + prob.m_plat * rs * rs), v

    def rk4_step(th, w, x, c, jo):
        h = prob.dt
        h2, h6 = 0.5 * h, h / 6.0
        a1, v1 = rhs(th, w, c, jo)
        w2 = w + h2 * a1
        a2, v2 = rhs(th + h2 * w, w2, c, jo)
        w3 = w + h2 * a2
        a3, v3 = rhs(th + h2 * w2, w3, c, jo)
        w4 = w + h * a3
        a4, v4 = rhs(th + h * w3, w4, c, jo)
        return (th + h6 * (w + 2 * w2 + 2 * w3 + w4),
                w + h6 * (a1 + 2 * a2 + 2 * a3 + a4),
                x + h6 * (v1 + 2 * v2 + 2 * v3 + v4))

    z = ca.SX.sym("z", 3)
    cs = ca.SX.sym("C", nk, 4)
    jos = ca.SX.sym("JO")

    def block(steps, name):
        th, w, x = z[0], z[1], z[2]
        for _ in range(steps):
            th, w, x = rk4_step(th, w, x, cs, jos)
        return ca.Function(name, [z, cs, jos], [ca.vertcat(th, w, x)])

    p = ca.MX.sym("p", nk)
    c = ca.reshape(ca.mtimes(ca.DM(prob.lflat), p), 4, nk).T
    jo = prob.jfac * ca.dot(ca.DM(prob.gl_w), ca.exp(4.0 * ca.mtimes(ca.DM(prob.egl), p)))
    z0 = ca.DM([prob.theta0, prob.omega0, 0.0])
    blk = block(prob.m, "blk")
    if prob.m0 == prob.m:
        zs = blk.mapaccum("acc", prob.nout)(z0, c, jo)
    else:
        z1 = block(prob.m0, "first")(z0, c, jo)
        zs = ca.horzcat(z1, blk.mapaccum("acc", prob.nout - 1)(z1, c, jo))
    row = {"theta": 0, "omega": 1, "x": 2}.get(prob.channel)
    if row is not None:
        return p, zs[row, :].T
    wdot, v = rhs(z[0], z[1], cs, jos)
    rate = {
        "v": v,
        "theta_ddot": wdot,
        # a = dv/dt along the run: (dv/dtheta) w + (dv/dw) w'.
        "a": ca.jacobian(v, z[0]) * z[1] + ca.jacobian(v, z[1]) * wdot,
    }[prob.channel]
    at = ca.Function("rate", [z, cs, jos], [rate])
    return p, at.map(prob.nout)(zs, c, jo).T


class TargetReached(Exception):
    pass


class Tracker:
    """Records the first time, iteration and point with RMS under the tolerance."""

    def __init__(self, tol, stop):
        self.tol, self.stop = tol, stop
        self.t0 = time.perf_counter()
        self.t_target = self.it_target = self.p_target = None

    def note(self, p, rms_now, it):
        if self.t_target is None and rms_now < self.tol:
            self.t_target = time.perf_counter() - self.t0
            self.it_target = it
            self.p_target = np.array(p, float)
            return self.stop
        return False


def build_solver(ca, prob, max_iter):
    """The NLP and its IPOPT solver (Gauss-Newton Hessian, adaptive mu, the callback)."""
    p, y = build_graph(ca, prob)
    r = y - ca.DM(prob.values)
    rows = prob.constraint_rows(*(ca.mtimes(ca.DM(e), p) for e in prob.ec), ca.exp)
    g = ca.vertcat(*rows) if rows else ca.MX(0, 1)
    ng = g.shape[0]
    nlp = {"x": p, "f": 0.5 * ca.dot(r, r), "g": g}
    jr = ca.jacobian(y, p)
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    hgn = lam_f * ca.mtimes(jr.T, jr) + ca.hessian(ca.dot(lam_g, g), p)[0]
    holder = {"tr": Tracker(prob.tol, False), "it": -1}
    holder["cb"] = make_callback(ca, holder, prob.nk, ng, prob.nout)  # keep a reference (else GC'd)
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.mu_strategy": "adaptive", "ipopt.max_iter": max_iter,
            "hess_lag": ca.Function("hgn", [p, ca.MX.sym("pp", 0, 1), lam_f, lam_g], [ca.triu(hgn)]),
            "iteration_callback": holder["cb"]}
    solver = ca.nlpsol("S", "ipopt", nlp, opts)
    sim = ca.Function("F", [p], [y])
    return solver, holder, sim


def solve_problem(ca, prob, reps, full, max_iter):
    t0 = time.perf_counter()
    solver, holder, sim = build_solver(ca, prob, max_iter)
    build_s = time.perf_counter() - t0
    lbx, ubx = prob.plo, prob.phi

    def run(stop):
        holder["tr"] = tr = Tracker(prob.tol, stop)
        holder["it"] = -1  # IPOPT's iteration 0 -> 0
        tr.t0 = time.perf_counter()
        sol = solver(x0=prob.p0, lbx=lbx, ubx=ubx, lbg=0, ubg=ca.inf)
        st = solver.stats()
        return {"t_target": tr.t_target, "it_target": tr.it_target, "p_target": tr.p_target,
                "p": np.array(sol["x"]).ravel(), "iter": int(st["iter_count"]),
                "status": st["return_status"], "t_total": time.perf_counter() - tr.t0}

    runs = [run(not full)]
    runs += [run(runs[0]["t_target"] is not None) for _ in range(reps - 1)]
    return build_s, runs, sim


def checks(prob, ca, sim):
    """The forward model against the Rust values in the file and against CasADi's graph."""
    out = {}
    x_p0 = simulate_p(prob, prob.p0)
    out["casadi_vs_python_at_p0"] = float(np.abs(np.array(sim(prob.p0)).ravel() - x_p0).max())
    chk = prob.raw.get("check", {})
    if "values_at_p0" in chk:
        out["python_vs_rust_at_p0"] = float(np.abs(x_p0 - np.asarray(chk["values_at_p0"])).max())
    if "j_o_at_p0" in chk:
        out["j_o_rel_diff_at_p0"] = abs(prob.j_o(prob.p0) / chk["j_o_at_p0"] - 1.0)
    truth = simulate_truth(prob, ca)
    if truth is not None:
        out["python_truth_vs_rust_truth"] = float(np.abs(truth - prob.truth_values).max())
    return out


def report(prob, build_s, runs, chk, full):
    """One record per problem: times, iterations, RMS (against the target and the truth)."""
    tt = [r["t_target"] for r in runs]
    first = runs[0]
    p_final = first["p"]
    p_target = first["p_target"] if first["p_target"] is not None else p_final
    sim_final = simulate_p(prob, p_final)
    sim_target = simulate_p(prob, p_target)
    g_target = prob.constraints_np(p_target)
    rec = {
        "name": prob.name, "file": prob.path, "channel": prob.channel, "knots": prob.nk,
        "tolerance": prob.tol, "build_s": build_s, "reps": len(runs),
        "t_target_median_s": statistics.median(tt) if all(t is not None for t in tt) else None,
        "t_target_all_s": tt, "iterations_to_target": first["it_target"],
        "iterations_run": first["iter"], "ipopt_status": first["status"],
        "full_run": full,
        "final_rms": rms(sim_final, prob.values),
        "rms_at_target": rms(sim_target, prob.values),
        "rms_truth_at_target": rms(sim_target, prob.truth_values),
        "rms_truth_final": rms(sim_final, prob.truth_values),
        "constraint_min_at_target": float(g_target.min()) if len(g_target) else None,
        "bounds_ok_at_target": bool(np.all(p_target >= prob.plo - 1e-12) and np.all(p_target <= prob.phi + 1e-12)),
        "p_target": list(map(float, p_target)), "p_final": list(map(float, p_final)),
        "checks": chk,
    }
    t = rec["t_target_median_s"]
    print(f"anchor {prob.name}: t_target_s={'none' if t is None else f'{t:.4f}'} "
          f"iterations_to_target={rec['iterations_to_target']} final_rms={rec['final_rms']:.4e} "
          f"rms_truth_at_target={rec['rms_truth_at_target']:.4e} tolerance={prob.tol:.1e} "
          f"constraint_min={rec['constraint_min_at_target']} build_s={build_s:.2f} "
          f"status={first['status']} checks={ {k: float(f'{v:.2e}') for k, v in chk.items()} }", flush=True)
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("problems", nargs="+", help="problem JSON files (written by cargo bench --bench recovery)")
    ap.add_argument("--reps", type=int, default=3, help="solves per problem (median time to target)")
    ap.add_argument("--full", action="store_true", help="first solve to IPOPT's own termination")
    ap.add_argument("--max-iter", type=int, default=300, help="IPOPT's iteration cap")
    ap.add_argument("--out", default=None, help="write every problem's record to this JSON file")
    args = ap.parse_args()
    if args.reps < 1:
        ap.error("--reps: expected at least 1")
    import casadi as ca
    records = []
    try:
        problems = [Problem(path) for path in args.problems]
    except (InputError, OSError, ValueError, KeyError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    for prob in problems:
        build_s, runs, sim = solve_problem(ca, prob, args.reps, args.full, args.max_iter)
        records.append(report(prob, build_s, runs, checks(prob, ca, sim), args.full))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"anchor": "casadi_ipopt_gn_adaptive", "casadi": ca.__version__,
                       "numpy": np.__version__, "python": sys.version.split()[0],
                       "problems": records}, fh, indent=1)


if __name__ == "__main__":
    main()
