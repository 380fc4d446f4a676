"""The forward run outside CasADi, in plain Python floats: it makes a
written benchmark's target, reports the RMS of a solution and checks the
CasADi graph independently of CasADi; it steps model.py's equations."""
import math

import numpy as np

from model import MATH, piece, rates, rk4_step
from problem import STATE_ROWS, TWO_PI


def simulate(prob, shape, jo):
    """RK4 from (theta0, omega0); shape(theta) -> (R, R'). The channel at the output times."""
    wdot_v = lambda th, w: rates(prob, *shape(th), w, jo, MATH)
    th, w, x = prob.theta0, prob.omega0, 0.0
    out = []
    for n in range(1, prob.nsteps + 1):
        th, w, x = rk4_step(wdot_v, th, w, x, prob.dt)
        if prob.output_index(n) is not None:
            out.append(channel_at(prob, shape, wdot_v, th, w, x))
    return np.array(out)


def channel_at(prob, shape, wdot_v, th, w, x):
    """The channel at one state. a = (dv/dtheta) w + (dv/dw) w' with dv/dw =
    -R sin psi and dv/dtheta by a central difference (the check's own route;
    the graph differentiates exactly)."""
    if prob.channel in STATE_ROWS:
        return (th, w, x)[STATE_ROWS[prob.channel]]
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
    """theta -> (R, R') of the spline through p, in plain Python floats."""
    coef = (prob.lflat @ p).reshape(prob.nk, 4).tolist()

    def shape(th):
        u = (th - prob.k0) % TWO_PI
        i = min(int(u / prob.hk), prob.nk - 1)
        return piece(coef[i], u - i * prob.hk, math.exp)

    return shape


def simulate_p(prob, p):
    """The channel at the output times for spline parameters p."""
    p = np.asarray(p, float)
    return simulate(prob, spline_shape(prob, p), prob.j_o(p))


def simulate_truth(prob, ca):
    """A problem file's true formula run: R, R' by CasADi's differentiation of
    the formula, J_O by 512 panels of 8-point Gauss-Legendre over its range
    (None when the file names no truth)."""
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
    """Root-mean-square difference of two series."""
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))
