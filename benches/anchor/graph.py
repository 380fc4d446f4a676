"""The CasADi graph of a problem's forward run and the IPOPT solver on it.

The anchor's formulation is the MX graph: an SX function of the RK4 steps
between two outputs, run by mapaccum; IPOPT with a Gauss-Newton Hessian of
the Lagrangian (lam_f J^T J plus the constraints' exact Hessians), the
adaptive barrier strategy and an iteration callback that stops IPOPT at
the first iterate whose RMS error is under the tolerance. build_solver
also poses the exact and L-BFGS Hessians and IPOPT's monotone barrier, and
Symbolic also builds formulations.py's other graphs (SX unrolled, CasADi's
integrator): the comparison that the anchor's formulation was chosen by.
"""
import time

import numpy as np

from ipopt_callback import make_callback
from model import casadi_ops, piece, rates, rk4_step
from problem import STATE_ROWS, TWO_PI
from tracking import Tracker

class Symbolic:
    """The model's right-hand side on CasADi symbols: piece coefficients C
    (knots x 4) and J_O as arguments, so one SX block serves every p."""

    def __init__(self, ca, prob):
        self.ca, self.prob = ca, prob
        self.ops = casadi_ops(ca)

    def shape(self, th, c):
        """(R, R') at theta; the piece picked by an indicator dot product."""
        ca, prob = self.ca, self.prob
        u = (th - prob.k0) - TWO_PI * ca.floor((th - prob.k0) / TWO_PI)
        fi = ca.fmin(ca.floor(u / prob.hk), prob.nk - 1)
        s = u - fi * prob.hk
        ind = ca.vertcat(*[fi == j for j in range(prob.nk)])
        c = ca.mtimes(ind.T, c)
        return piece((c[0], c[1], c[2], c[3]), s, ca.exp)

    def rhs(self, th, w, c, jo):
        """(w', v) at (theta, w)."""
        return rates(self.prob, *self.shape(th, c), w, jo, self.ops)

    def step(self, state, c, jo):
        """One RK4 step of (theta, w, x)."""
        return rk4_step(lambda th, w: self.rhs(th, w, c, jo), *state, self.prob.dt)

    def coef_and_jo(self, p):
        """The piece coefficients (knots x 4) and J_O of the knot values p."""
        ca, prob = self.ca, self.prob
        c = ca.reshape(ca.mtimes(ca.DM(prob.lflat), p), 4, prob.nk).T
        jo = prob.jfac * ca.dot(ca.DM(prob.gl_w), ca.exp(4.0 * ca.mtimes(ca.DM(prob.egl), p)))
        return c, jo

    def observe(self, zs, c, jo):
        """The channel at the output states zs (3 x outputs), as a column."""
        ca, prob = self.ca, self.prob
        row = STATE_ROWS.get(prob.channel)
        if row is not None:
            return zs[row, :].T
        z = ca.SX.sym("z", 3)
        cs = ca.SX.sym("C", prob.nk, 4)
        jos = ca.SX.sym("JO")
        wdot, v = self.rhs(z[0], z[1], cs, jos)
        rate = {
            "v": v,
            "theta_ddot": wdot,
            # a = dv/dt along the run: (dv/dtheta) w + (dv/dw) w'.
            "a": ca.jacobian(v, z[0]) * z[1] + ca.jacobian(v, z[1]) * wdot,
        }[prob.channel]
        at = ca.Function("rate", [z, cs, jos], [rate])
        return at.map(prob.nout)(zs, c, jo).T


def build_graph(ca, prob):
    """(p, y): p the knot values (MX), y the channel at the output times; the RK4
    steps between two outputs are an SX block, run by mapaccum."""
    sym = Symbolic(ca, prob)
    z = ca.SX.sym("z", 3)
    cs = ca.SX.sym("C", prob.nk, 4)
    jos = ca.SX.sym("JO")

    def block(steps, name):
        state = (z[0], z[1], z[2])
        for _ in range(steps):
            state = sym.step(state, cs, jos)
        return ca.Function(name, [z, cs, jos], [ca.vertcat(*state)])

    p = ca.MX.sym("p", prob.nk)
    c, jo = sym.coef_and_jo(p)
    z0 = ca.DM([prob.theta0, prob.omega0, 0.0])
    blk = block(prob.m, "blk")
    if prob.m0 == prob.m:
        zs = blk.mapaccum("acc", prob.nout)(z0, c, jo)
    else:
        z1 = block(prob.m0, "first")(z0, c, jo)
        zs = ca.horzcat(z1, blk.mapaccum("acc", prob.nout - 1)(z1, c, jo))
    return p, sym.observe(zs, c, jo)


def constraints_sym(ca, prob, p):
    """The constraint rows on the knot values p, stacked (0 x 1 when there are none)."""
    rows = prob.constraint_rows(*(ca.mtimes(ca.DM(e), p) for e in prob.ec), ca.exp)
    return ca.vertcat(*rows) if rows else type(p)(0, 1)


def gauss_newton_hessian(ca, p, jr, g, fo):
    """hess_lag for IPOPT: lam_f J^T J plus the constraints' exact Hessians."""
    T = type(p)
    lam_f, lam_g = T.sym("lam_f"), T.sym("lam_g", g.shape[0])
    hgn = lam_f * ca.mtimes(jr.T, jr) + ca.hessian(ca.dot(lam_g, g), p)[0]
    return ca.Function("hgn", [p, T.sym("pp", 0, 1), lam_f, lam_g], [ca.triu(hgn)], fo)


def build_solver(ca, prob, p, y, hessian="gn", adaptive=True, max_iter=None, fo=None, jr=None):
    """IPOPT on f = 1/2 |y - target|^2 with the shape constraints, quiet, with
    the tracking callback. hessian: 'gn' (Gauss-Newton), 'exact' or 'lbfgs';
    adaptive: IPOPT's adaptive mu strategy (else its monotone default);
    max_iter None keeps IPOPT's own cap; fo: CasADi function options (jit)."""
    fo = fo or {}
    r = y - ca.DM(prob.values)
    g = constraints_sym(ca, prob, p)
    nlp = {"x": p, "f": 0.5 * ca.dot(r, r), "g": g}
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", **fo}
    if adaptive:
        opts["ipopt.mu_strategy"] = "adaptive"
    if max_iter is not None:
        opts["ipopt.max_iter"] = max_iter
    if hessian == "lbfgs":
        opts["ipopt.hessian_approximation"] = "limited-memory"
    elif hessian == "gn":
        opts["hess_lag"] = gauss_newton_hessian(ca, p, ca.jacobian(y, p) if jr is None else jr, g, fo)
    holder = {"tr": None, "it": -1}
    holder["cb"] = make_callback(ca, holder, prob.nk, g.shape[0], prob.nout)  # keep a reference (else GC'd)
    opts["iteration_callback"] = holder["cb"]
    return ca.nlpsol("S", "ipopt", nlp, opts), holder


def run_ipopt(ca, prob, solver, holder, stop):
    """One solve from p0: times, iterations and IPOPT's counters."""
    holder["tr"] = tr = Tracker(prob.tol, stop)
    holder["it"] = -1  # IPOPT's iteration 0 -> 0
    tr.t0 = time.perf_counter()
    sol = solver(x0=prob.p0, lbx=prob.plo, ubx=prob.phi, lbg=0, ubg=ca.inf)
    t = time.perf_counter() - tr.t0
    st = solver.stats()
    return {"t_total": t, "t_target": tr.t_target, "p": np.array(sol["x"]).ravel(), "p_target": tr.p_target,
            "iter": int(st["iter_count"]), "iter_target": tr.it_target,
            "return_status": st["return_status"],
            "n_f": int(st.get("n_call_nlp_f", 0)), "n_grad_f": int(st.get("n_call_nlp_grad_f", 0)),
            "n_jac_g": int(st.get("n_call_nlp_jac_g", 0)),
            "n_hess_l": int(st.get("n_call_nlp_hess_l", 0)),
            "t_wall_f": float(st.get("t_wall_nlp_f", 0)),
            "t_wall_grad_f": float(st.get("t_wall_nlp_grad_f", 0)),
            "t_wall_hess_l": float(st.get("t_wall_nlp_hess_l", 0))}
