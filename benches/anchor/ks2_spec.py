"""The recover_ks2 benchmark as the anchor's problem, built field by field
from its written definition (docs/benchmark_recover_ks2.md), so that the
headline ratio is measured against the definition itself and not against
a file derived from kinshape's own run.

Recover the log-radius knots of a 2D kinetic shape (periodic cubic spline
in log R, 16 knots) from the platform displacement it produces: plate
rho = 633 kg/m^3, t = 0.0159 m; Fv = 120 N, m_plat = 2.50 kg; mu_s = 0.350,
mu_k = 0.125, C_f = 9.0, eps = 0.01; RK4 h = 1/1200 s over 0.8 s from rest
at theta0 = 4.9; target x(k/120), k = 1..96, from the same integrator with
R_true = 0.127 exp(-0.71 cos theta) and J_O of R_true exactly; knots
2 pi j/16; J_O of the spline by 4-point Gauss-Legendre per knot interval;
0.02 <= R <= 0.40 and R^2 + 2R'^2 - R R'' >= 0 at 256 angles; start
p_j = ln 0.127 - 0.30 cos theta_j; converged at RMS < 0.5 mm. IPOPT keeps
its own iteration cap (3000).
"""
import math

import numpy as np

from forward import simulate
from problem import TWO_PI, Problem

NAME = "recover_ks2"
R0_TRUE, A_TRUE = 0.127, 0.71  # R_true = R0 exp(-A cos theta)
NK = 16


def fields():
    """The definition's constants in the problem file's fields."""
    knots = TWO_PI / NK * np.arange(NK)
    return {
        "name": NAME, "periodic": True, "knots": knots,
        "theta0": 4.9, "omega0": 0.0, "dt": 1.0 / 1200.0, "channel": "x",
        "times": [k / 120.0 for k in range(1, 97)],
        "p0": math.log(R0_TRUE) - 0.30 * np.cos(knots),
        "constraints": {"r_min": 0.02, "r_max": 0.40, "convex": True,
                        "convexity_margin": 0.0, "samples": 256},
        "plate": {"density": 633.0, "thickness": 0.0159},
        "quadrature_points": 4,
        "rig": {"fv": 120.0, "platform_mass": 2.50,
                "friction": {"mu_s": 0.350, "mu_k": 0.125, "c_f": 9.0, "eps": 0.01}},
        "rms_tolerance": 5e-4,
    }


def shape_true(th):
    """(R, R') of the true shape."""
    r = R0_TRUE * math.exp(-A_TRUE * math.cos(th))
    return r, r * A_TRUE * math.sin(th)


def problem():
    """The benchmark's problem, its target the true shape's run."""
    prob = Problem(fields(), NAME)
    jfac = prob.jfac
    # exact: int_0^2pi exp(-4a cos) = 2 pi I0(4a)
    jo_true = jfac * R0_TRUE**4 * TWO_PI * float(np.i0(4 * A_TRUE))
    prob.set_target(simulate(prob, shape_true, jo_true))
    gl_r = R0_TRUE * np.exp(-A_TRUE * np.cos(prob.gl_theta))
    prob.notes = {"J_O_true_exact": jo_true, "J_O_true_GL64": jfac * float(prob.gl_w @ gl_r**4)}
    return prob
