"""The platform model written once, in whatever arithmetic the caller hands
in (plain Python floats, numpy arrays or CasADi symbols), so that the
check's run, the SciPy formulations' batched run and the CasADi graph are
the same sequence of operations and differ only in what they run on.

Physics: the paper-literal platform model of "Two-Dimensional Kinetic Shape
Dynamics" (Section 4): psi = atan2(R, R'), J = J_O + m_plat (R sin psi)^2,
w' = -Fv R [cos psi - mu(v) sin psi] / J, v = -R sin psi w, x' = v, with the
smoothed friction law mu(v) = tanh(v/eps) [mu_k + (mu_s - mu_k) e^(-C_f|v|)]
+ mu_k v; classic RK4 at a fixed step on (theta, w, x).
"""
import math
from types import SimpleNamespace

import numpy as np

MATH = SimpleNamespace(atan2=math.atan2, sin=math.sin, cos=math.cos, tanh=math.tanh,
                       exp=math.exp, fabs=abs)
NUMPY = SimpleNamespace(atan2=np.arctan2, sin=np.sin, cos=np.cos, tanh=np.tanh,
                        exp=np.exp, fabs=np.abs)


def casadi_ops(ca):
    """CasADi's functions under the names the model uses."""
    return SimpleNamespace(atan2=ca.atan2, sin=ca.sin, cos=ca.cos, tanh=ca.tanh,
                           exp=ca.exp, fabs=ca.fabs)


def piece(c, s, exp):
    """R and R' on one spline piece: S = c0 + c1 s + c2 s^2 + c3 s^3, R = exp(S)."""
    c0, c1, c2, c3 = c
    r = exp(c0 + s * (c1 + s * (c2 + s * c3)))
    return r, r * (c1 + s * (2.0 * c2 + 3.0 * s * c3))


def rates(prob, r, rp, w, jo, ops):
    """(w', v) at a contact of radius r, slope rp and rate w."""
    psi = ops.atan2(r, rp)
    sp, cp = ops.sin(psi), ops.cos(psi)
    rs = r * sp
    v = -rs * w
    mu = prob.mu(v, ops.tanh, ops.exp, ops.fabs)
    return -prob.fv * r * (cp - mu * sp) / (jo + prob.m_plat * rs * rs), v


def rk4_step(rate, th, w, x, h):
    """One classic RK4 step of (theta, w, x); rate(theta, w) -> (w', v)."""
    h2, h6 = 0.5 * h, h / 6.0
    a1, v1 = rate(th, w)
    w2 = w + h2 * a1
    a2, v2 = rate(th + h2 * w, w2)
    w3 = w + h2 * a2
    a3, v3 = rate(th + h2 * w2, w3)
    w4 = w + h * a3
    a4, v4 = rate(th + h * w3, w4)
    return (th + h6 * (w + 2 * w2 + 2 * w3 + w4),
            w + h6 * (a1 + 2 * a2 + 2 * a3 + a4),
            x + h6 * (v1 + 2 * v2 + 2 * v3 + v4))
