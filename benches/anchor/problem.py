"""A recovery problem as the anchor solves it: its constants, the spline's
linear maps, the shape constraints and the target.

Every problem the anchor takes is one of these: a JSON file that
tests/common/recovery.rs's anchor_json writes (Problem.from_file), or a
written benchmark whose definition builds it field by field
(ks2_spec.py), so that one model serves both.

Fields (SI units, angles in rad): name; periodic (true); knots (ln R's
knots, evenly over one turn); theta0, omega0 (the release); dt (the RK4
step); channel (x, v, a, theta, omega or theta_ddot); times, values (the
target, noise included); truth_values (the noise-free target, optional);
truth ({formula, from, to}, optional: only for the check of the forward
model); p0 (the start, ln R at the knots); constraints ({r_min, r_max,
convex, convexity_margin, samples}); plate ({density, thickness});
quadrature_points (Gauss-Legendre points per knot interval for J_O); rig
({fv, platform_mass, friction: {mu_s, mu_k, c_f, eps}}); rms_tolerance;
check ({values_at_p0, j_o_at_p0}: kinshape's own run at p0, optional).

Shape: R = exp(S), S the periodic interpolating cubic spline through ln R
at evenly spaced knots; J_O = rho t / 4 int R^4 by Gauss-Legendre per knot
interval.  Constraints at evenly spaced angles: r_min <= R <= r_max and
R^2 + 2R'^2 - R R'' >= margin R^2; bounds ln r_min <= p <= ln r_max.
"""
import json
import math

import numpy as np

TWO_PI = 2.0 * math.pi
CHANNELS = ("x", "v", "a", "theta", "omega", "theta_ddot")
# The state (theta, omega, x) is what the integrator carries; the other
# channels are rates evaluated at the state.
STATE_ROWS = {"theta": 0, "omega": 1, "x": 2}
# IPOPT's iteration cap for problems from files (the recovery bench's).
FILE_MAX_ITER = 300


class InputError(Exception):
    """A problem that this anchor cannot solve: names the source and field."""


class Problem:
    """A recovery problem: constants, the spline's linear maps, the target."""

    def __init__(self, d, source):
        """Everything but the target, from the fields in d (see the module's docstring)."""
        self.path = source
        self.raw = d
        self.name = d.get("name", source)
        self.max_iter = None  # IPOPT's own cap unless the source sets one
        self.notes = {}       # what a written benchmark adds to its report
        if not self._field("periodic"):
            raise InputError(f"{source}: periodic: expected true (this anchor solves closed shapes)")
        self._read_knots()
        self.theta0 = float(self._field("theta0"))
        self.omega0 = float(d.get("omega0", 0.0))
        self.dt = float(self._field("dt"))
        self.channel = self._field("channel")
        if self.channel not in CHANNELS:
            raise InputError(f"{source}: channel: expected one of {', '.join(CHANNELS)}, got {self.channel!r}")
        self.times = np.asarray(self._field("times"), float)
        self._steps()
        self.p0 = np.asarray(self._field("p0"), float)
        if len(self.p0) != self.nk:
            raise InputError(f"{source}: p0: expected {self.nk} values (one per knot)")
        self._read_constraints(self._field("constraints"))
        plate = self._field("plate")
        self.jfac = float(plate["density"]) * float(plate["thickness"]) / 4.0
        self.qpoints = int(self._field("quadrature_points"))
        self._read_rig(self._field("rig"))
        self.tol = float(self._field("rms_tolerance"))
        self._linear_maps()

    @classmethod
    def from_file(cls, path):
        """A problem file, its target included; IPOPT capped at FILE_MAX_ITER iterations."""
        with open(path) as fh:
            d = json.load(fh)
        prob = cls(d, path)
        prob.max_iter = FILE_MAX_ITER
        values = np.asarray(prob._field("values"), float)
        prob.set_target(values, np.asarray(d.get("truth_values", values), float))
        return prob

    def set_target(self, values, truth_values=None):
        """The target (noise included) and the noise-free truth (the target if not given)."""
        if len(values) != len(self.times):
            raise InputError(f"{self.path}: values: expected one value per time (at least 2)")
        self.values = np.asarray(values, float)
        self.truth_values = self.values if truth_values is None else np.asarray(truth_values, float)

    def _field(self, key):
        if key not in self.raw:
            raise InputError(f"{self.path}: {key}: missing")
        return self.raw[key]

    def _read_knots(self):
        self.knots = np.asarray(self._field("knots"), float)
        self.nk = nk = len(self.knots)
        self.hk = TWO_PI / nk
        if nk < 3 or np.abs(np.diff(self.knots) - self.hk).max() > 1e-9:
            raise InputError(f"{self.path}: knots: expected >= 3 evenly spaced knots over one turn")
        self.k0 = float(self.knots[0])

    def _steps(self):
        """Output times as RK4 step counts: the first after m0 steps, then every m."""
        if len(self.times) < 2:
            raise InputError(f"{self.path}: values: expected one value per time (at least 2)")
        k = self.times / self.dt
        if np.abs(k - np.round(k)).max() > 1e-6:
            raise InputError(f"{self.path}: times: expected multiples of dt = {self.dt} s")
        k = np.round(k).astype(int)
        gaps = np.diff(k)
        if k[0] < 1 or gaps.min() != gaps.max() or gaps[0] < 1:
            raise InputError(f"{self.path}: times: expected evenly spaced times after t = 0")
        self.m0, self.m, self.nout = int(k[0]), int(gaps[0]), len(k)
        self.nsteps = self.m0 + self.m * (self.nout - 1)

    def output_index(self, n):
        """Which output the state after RK4 step n (from 1) is, or None."""
        k, rem = divmod(n - self.m0, self.m)
        return k if rem == 0 and k >= 0 else None

    def _read_constraints(self, c):
        self.r_min, self.r_max = c.get("r_min"), c.get("r_max")
        self.convex = bool(c.get("convex", True))
        self.margin = float(c.get("convexity_margin", 0.0))
        self.samples = int(c.get("samples", 256))
        self.plo = math.log(self.r_min) if self.r_min else -np.inf
        self.phi = math.log(self.r_max) if self.r_max else np.inf

    def _read_rig(self, rig):
        self.fv, self.m_plat = float(rig["fv"]), float(rig["platform_mass"])
        fr = rig["friction"]
        self.mu_s, self.mu_k = float(fr["mu_s"]), float(fr["mu_k"])
        self.c_f, self.eps = float(fr["c_f"]), float(fr["eps"])

    def _linear_maps(self):
        """The spline, J_O's quadrature and the constraint angles as matrices on p,
        so that every model (numpy, plain Python, CasADi) is linear in p up to exp."""
        nk = self.nk
        self.lmat = self._spline_matrix()
        self.lflat = self.lmat.reshape(nk * 4, nk)  # row j*4+k
        glx, glw = np.polynomial.legendre.leggauss(self.qpoints)
        self.gl_theta = (self.knots[:, None] + 0.5 * self.hk * (1 + glx[None, :])).ravel()
        self.gl_w = np.tile(0.5 * self.hk * glw, nk)
        self.egl = self.eval_matrices(self.gl_theta)[0]
        check = self.k0 + TWO_PI * np.arange(self.samples) / self.samples
        self.ec = self.eval_matrices(check)

    def _spline_matrix(self):
        """Periodic cubic spline (uniform knots) as a linear map p -> piece coefficients:
        on [theta_j, theta_j + h], s = theta - theta_j, S = c0 + c1 s + c2 s^2 + c3 s^3."""
        nk, hk = self.nk, self.hk
        eye = np.eye(nk)
        a = 4 * eye + np.roll(eye, 1, 1) + np.roll(eye, -1, 1)  # M_{j-1} + 4 M_j + M_{j+1}
        d2 = -2 * eye + np.roll(eye, 1, 1) + np.roll(eye, -1, 1)
        mmap = np.linalg.solve(a, 6.0 / hk**2 * d2)  # the moments M = mmap p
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
        """J_O of the spline shape by the problem's quadrature."""
        return self.jfac * float(self.gl_w @ np.exp(4.0 * (self.egl @ p)))

    def constraint_rows(self, s, s1, s2, exp):
        """g >= 0 from S, S', S'' at the constraint angles (numpy or CasADi):
        the bound rows first, the convexity row last."""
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
        """Every constraint row at p, in one array (numpy)."""
        rows = self.constraint_rows(*(e @ p for e in self.ec), np.exp)
        return np.concatenate(rows) if rows else np.zeros(0)

    def mu(self, v, tanh, exp, fabs):
        """The smoothed friction law, in the arithmetic of the caller's module."""
        return tanh(v / self.eps) * (self.mu_k + (self.mu_s - self.mu_k) * exp(-self.c_f * fabs(v))) + self.mu_k * v
