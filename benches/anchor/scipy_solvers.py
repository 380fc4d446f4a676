"""The SciPy formulations of formulations.py's comparison: least_squares
(trf) and SLSQP with finite-difference derivatives, each on the plain-Python
run or on a numpy run batched over the FD columns, so that the comparison
shows what a general-purpose solver without derivatives reaches on the
same model (model.py). The batched run takes the state channels (x, theta,
omega)."""
import time

import numpy as np

from forward import simulate_p
from model import NUMPY, piece, rates, rk4_step
from problem import STATE_ROWS, TWO_PI, InputError
from tracking import TargetReached, Tracker, repeat_runs


def simulate_batch(prob, P):
    """Numpy forward run vectorised over parameter vectors P (B x knots) -> (B x outputs):
    the SciPy formulations' model (state channels only)."""
    if prob.channel not in STATE_ROWS:
        raise InputError(f"{prob.path}: channel: the batched numpy run takes x, theta or omega")
    P = np.atleast_2d(np.asarray(P, float))
    B = P.shape[0]
    C = (P @ prob.lflat.T).reshape(B, prob.nk, 4)
    JO = prob.jfac * (np.exp(4.0 * (P @ prob.egl.T)) @ prob.gl_w)
    ar = np.arange(B)

    def wdot_v(th, w):
        u = np.mod(th - prob.k0, TWO_PI)
        i = (u / prob.hk).astype(np.intp)
        np.minimum(i, prob.nk - 1, out=i)
        c = C[ar, i]  # B x 4
        r, rp = piece(c.T, u - i * prob.hk, np.exp)
        return rates(prob, r, rp, w, JO, NUMPY)

    state = (np.full(B, prob.theta0), np.full(B, prob.omega0), np.zeros(B))
    out = np.empty((B, prob.nout))
    for n in range(1, prob.nsteps + 1):
        state = rk4_step(wdot_v, *state, prob.dt)
        k = prob.output_index(n)
        if k is not None:
            out[:, k] = state[STATE_ROWS[prob.channel]]
    return out


def batched_workers(prob, tr, reduce=list):
    """scipy's workers(fun, iterable of x) for the FD columns: one numpy batch."""
    def workers(fun, it):
        X = np.array(list(it))
        Y = simulate_batch(prob, X) - prob.values
        tr.nfev += len(X)
        return reduce(Y)
    return workers


def one_run(prob, kind):
    """The forward run SciPy calls per point: plain Python, or the numpy batch of one."""
    if kind == "scalar":
        return lambda p: simulate_p(prob, p)
    return lambda p: simulate_batch(prob, p[None, :])[0]


def tracked(prob, tr, sim1):
    """p -> residuals, counting simulations and raising TargetReached if the tracker says stop."""
    def residuals(p):
        r = sim1(p) - prob.values
        tr.nfev += 1
        if tr.note(p, float(np.sqrt(np.mean(r * r)))):
            raise TargetReached
        return r
    return residuals


def run_scipy(tr, solve):
    """Time solve(); the run's record, or only its time to the target if stopped there."""
    tr.t0 = time.perf_counter()
    try:
        res = solve()
    except TargetReached:
        return None, {"t_total": None, "t_target": tr.t_target, "stopped_at_target": True}
    t = time.perf_counter() - tr.t0
    return res, {"t_total": t, "t_target": tr.t_target, "p": res.x, "p_target": tr.p_target,
                 "nfev_sim": tr.nfev, "nfev_sim_target": tr.nfev_target, "njev": int(res.njev),
                 "status": int(res.status), "message": res.message}


def run_lsq(prob, kind, stop=False, **kw):
    """SciPy least_squares (trf, bounds on p, 2-point FD) from p0."""
    from scipy.optimize import least_squares
    tr = Tracker(prob.tol, stop)
    fun = tracked(prob, tr, one_run(prob, kind))
    opts = dict(jac="2-point", bounds=(prob.plo, prob.phi), method="trf")
    opts.update(kw)
    if kind == "numpy":
        opts["workers"] = batched_workers(prob, tr)
    res, out = run_scipy(tr, lambda: least_squares(fun, prob.p0.copy(), **opts))
    if res is not None:
        out["nfev"] = int(res.nfev)
    return out


def run_slsqp(prob, kind, stop=False, ftol=1e-14, maxiter=500):
    """SciPy SLSQP on f = 1/2 |r|^2 with bounds and the constraint rows, FD gradients."""
    from scipy.optimize import minimize
    tr = Tracker(prob.tol, stop)
    res_of = tracked(prob, tr, one_run(prob, kind))

    def f(p):
        r = res_of(p)
        return 0.5 * float(r @ r)

    opts = {"ftol": ftol, "maxiter": maxiter}
    if kind == "numpy":
        opts["workers"] = batched_workers(prob, tr, lambda Y: [0.5 * float(y @ y) for y in Y])
    bound = lambda b: None if np.isinf(b) else b
    cons = [{"type": "ineq", "fun": prob.constraints_np}] if len(prob.constraints_np(prob.p0)) else []
    res, out = run_scipy(tr, lambda: minimize(f, prob.p0.copy(), method="SLSQP",
                                              bounds=[(bound(prob.plo), bound(prob.phi))] * prob.nk,
                                              constraints=cons, options=opts))
    if res is not None:
        out["nit"] = int(res.nit)
    return out


def scipy_formulations(prob, reps, quick, record):
    """least_squares and SLSQP, each with the plain-Python and the batched numpy run."""
    print("SciPy least_squares (trf, bounds on p, default 2-point FD):", flush=True)
    record("lsq_trf_python", repeat_runs(lambda s: run_lsq(prob, "scalar", s), reps))
    record("lsq_trf_numpy_batched", repeat_runs(lambda s: run_lsq(prob, "numpy", s), reps))
    if not quick:
        record("lsq_trf_xscale_jac_python", repeat_runs(lambda s: run_lsq(prob, "scalar", s, x_scale="jac"), reps))
    print(f"SciPy SLSQP (bounds + {len(prob.constraints_np(prob.p0))} inequality constraints, "
          "FD gradients, ftol=1e-14):", flush=True)
    record("slsqp_python", repeat_runs(lambda s: run_slsqp(prob, "scalar", s), reps))
    record("slsqp_numpy_batched", repeat_runs(lambda s: run_slsqp(prob, "numpy", s), reps))
