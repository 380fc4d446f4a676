"""Every formulation the anchor was chosen from, on one problem: the
comparison behind docs/benchmark_recover_ks2.md's table of what other
tools reach (`anchor.py --formulations recover_ks2`). All solve the same
problem, same data, same forward model (model.py):

  lsq_trf_*   SciPy least_squares trf, bounds on p only, default 2-point FD
              Jacobian; _python: the plain-Python run per column;
              _numpy_batched: the numpy run, the FD columns as ONE batch
              (scipy's `workers` hook); _xscale_jac: with x_scale='jac'
  slsqp_*     SciPy SLSQP on f, bounds and the constraint rows, FD gradients
  ca_*        CasADi + IPOPT: SX (fully unrolled graph), MX (SX block +
              mapaccum), INT (CasADi's integrator 'rk'), MX_jit; Hessian
              exact / L-BFGS / Gauss-Newton (custom hess_lag), with IPOPT's
              default (monotone) or adaptive mu strategy. ca_MX_ipopt_gn_adaptive
              is the anchor itself.

The SciPy formulations and the batched run take the state channels (x,
theta, omega); on other channels only the CasADi ones run. Needs scipy
beside numpy and casadi.
"""
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time

import numpy as np

from forward import rms, simulate_p
from graph import Symbolic, build_graph, build_solver, run_ipopt
from problem import STATE_ROWS
from scipy_solvers import batched_workers, scipy_formulations, simulate_batch
from tracking import Tracker, repeat_runs

# (CasADi graph, jit, [(mode, Hessian, adaptive mu)]): the formulations ca_{graph}[_jit]_ipopt_{mode}
PLAN = [
    ("SX", False, [("exact", "exact", False), ("lbfgs", "lbfgs", False), ("gn", "gn", False),
                   ("gn_adaptive", "gn", True)]),
    ("MX", False, [("exact", "exact", False), ("exact_adaptive", "exact", True), ("lbfgs", "lbfgs", False),
                   ("gn", "gn", False), ("gn_adaptive", "gn", True)]),
    ("INT", False, [("lbfgs", "lbfgs", False), ("gn_adaptive", "gn", True)]),
]
JIT = ("MX", True, [("gn_adaptive", "gn", True)])
ANCHOR = "ca_MX_ipopt_gn_adaptive"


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


def check_solution(prob, p):
    """The shape's radius range and whether p keeps the bounds and convexity (to 1e-9)."""
    p = np.asarray(p, float)
    rows = prob.constraint_rows(*(e @ p for e in prob.ec), np.exp)
    convex = rows.pop() if prob.convex else np.zeros(1)
    bounds = np.concatenate(rows) if rows else np.zeros(1)
    radii = np.exp(prob.ec[0] @ p)
    return {"R_min": float(radii.min()), "R_max": float(radii.max()), "convex_min": float(convex.min()),
            "bounds_ok": bool(bounds.min() >= -1e-9), "convex_ok": bool(convex.min() >= -1e-9)}


def fmt(v, nd=3):
    """A number for the table: fixed for ordinary sizes, else nd significant digits."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}g}" if (abs(v) < 1e-2 or abs(v) >= 1e4) else f"{v:.2f}"
    return str(v)


# ----------------------------------------------------------------------------
# CasADi
# ----------------------------------------------------------------------------
def sx_graph(ca, prob):
    """Every RK4 step unrolled into one SX expression."""
    sym = Symbolic(ca, prob)
    p = ca.SX.sym("p", prob.nk)
    c, jo = sym.coef_and_jo(p)
    state = (ca.SX(prob.theta0), ca.SX(prob.omega0), ca.SX(0))
    zs = []
    for n in range(1, prob.nsteps + 1):
        state = sym.step(state, c, jo)
        if prob.output_index(n) is not None:
            zs.append(ca.vertcat(*state))
    return p, sym.observe(ca.horzcat(*zs), c, jo)


def integrator_graph(ca, prob):
    """CasADi's integrator plugin 'rk' (fixed-step RK4) over the output times, its
    nsteps steps spread by CasADi, so its run is close to, not the same as, the model's."""
    sym = Symbolic(ca, prob)
    nc = prob.nk * 4
    z = ca.SX.sym("z", 3)
    par = ca.SX.sym("par", nc + 1)
    a, v = sym.rhs(z[0], z[1], ca.reshape(par[:nc], 4, prob.nk).T, par[nc])
    dae = {"x": z, "p": par, "ode": ca.vertcat(z[1], a, v)}
    integ = ca.integrator("I", "rk", dae, 0.0, list(prob.times),
                          {"number_of_finite_elements": prob.nsteps, "simplify": True})
    p = ca.MX.sym("p", prob.nk)
    c, jo = sym.coef_and_jo(p)
    res = integ(x0=ca.DM([prob.theta0, prob.omega0, 0]), p=ca.vertcat(ca.reshape(c.T, nc, 1), jo))
    return p, sym.observe(res["xf"], c, jo)


GRAPHS = {"MX": build_graph, "SX": sx_graph, "INT": integrator_graph}


def plan(args):
    """The (graph, jit, modes) to run: all, or just --only's."""
    todo = PLAN + ([] if args.no_jit else [JIT])
    if args.only:
        todo = [(v, j, [m for m in ms if name_of(v, j, m[0]) == args.only]) for v, j, ms in todo]
        todo = [x for x in todo if x[2]]
    return todo


def name_of(variant, jit, mode):
    """A CasADi formulation's name in the records, e.g. ca_MX_ipopt_gn_adaptive."""
    return f"ca_{variant}{'_jit' if jit else ''}_ipopt_{mode}"


def casadi_formulations(ca, prob, res, args, reps, record):
    """The CasADi graphs and Hessians, with cwd a temp dir because nlpsol's jit drops a .c copy
    there; the dir goes once run_casadi's compiled functions are gone (they remove their own
    files as they go)."""
    jit_dir = tempfile.mkdtemp(prefix="ks2_casadi_jit_")  # keep generated C / .so out of the repo
    cwd = os.getcwd()
    os.chdir(jit_dir)
    try:
        return run_casadi(ca, prob, res, args, reps, record, jit_dir)
    finally:
        os.chdir(cwd)
        shutil.rmtree(jit_dir, ignore_errors=True)


def run_casadi(ca, prob, res, args, reps, record, jit_dir):
    """Every planned graph and mode; the anchor's solver and Jacobian for best_reachable."""
    jit_opts = {"jit": True, "compiler": "shell", "jit_cleanup": True,
                "jit_options": {"flags": ["-O2"], "verbose": False, "directory": jit_dir + os.sep}}
    anchor = None
    for variant, jit, modes in plan(args):
        built = build_variant(ca, prob, variant, jit_opts if jit else {}, res, args)
        for mode, hessian, adaptive in modes:
            name = name_of(variant, jit, mode)
            solver = ipopt_formulation(ca, prob, built, (name, hessian, adaptive), reps, record, res)
            if name == ANCHOR and solver is not None:
                anchor = (solver, built["Jx"])
    return anchor


def build_variant(ca, prob, variant, fo, res, args):
    """One graph, its forward Function and Jacobian, with their build times and timings."""
    tag = variant + ("_jit" if fo else "")
    t0 = time.perf_counter()
    p, y = GRAPHS[variant](ca, prob)
    t_graph = time.perf_counter() - t0
    t0 = time.perf_counter()
    F = ca.Function("F_" + tag, [p], [y], fo)
    F(prob.p0)
    t_F = time.perf_counter() - t0
    jr = ca.jacobian(y, p)
    t0 = time.perf_counter()
    Jx = ca.Function("J_" + tag, [p], [jr], fo)
    Jx(prob.p0)
    t_J = time.perf_counter() - t0
    dev = float(np.abs(np.array(F(prob.p0)).ravel() - simulate_p(prob, prob.p0)).max())
    res["meta"].setdefault("casadi_build", {})[tag] = {
        "graph_build_s": t_graph, "F_create_s": t_F, "J_create_s": t_J, "max_abs_diff_vs_python_sim": dev}
    if tag == "MX":
        res["meta"]["jac_p0_casadi_AD"] = np.array(Jx(prob.p0)).tolist()  # d y_k / d p_j at p0
    if tag == "SX":
        res["meta"]["casadi_build"][tag]["n_nodes_F"] = int(F.n_nodes())
        if args.sx_jit:
            sx_jit(ca, prob, p, y, res)
    fw = res["forward"]
    fw[f"casadi_{tag}_sim"] = tmed(lambda: F(prob.p0), 3, 1.0)
    fw[f"casadi_{tag}_jacobian_AD"] = tmed(lambda: Jx(prob.p0), 3, 1.0)
    print(f"CasADi {tag}: graph {t_graph:.2f} s, F {t_F:.2f} s, J {t_J:.2f} s, |x-x_py|max={dev:.1e}, "
          f"sim {fw[f'casadi_{tag}_sim']*1e3:.2f} ms, jac {fw[f'casadi_{tag}_jacobian_AD']*1e3:.2f} ms",
          flush=True)
    return {"p": p, "y": y, "jr": jr, "Jx": Jx, "fo": fo, "build_s": t_graph}


def sx_jit(ca, prob, p, y, res):
    """Compile the fully unrolled SX run alone and time it: gcc -O0 (-O1 takes > 13 min),
    in the current directory (casadi_formulations' temp dir)."""
    fo = {"jit": True, "compiler": "shell", "jit_cleanup": True,
          "jit_options": {"flags": ["-O0"], "verbose": False, "directory": os.getcwd() + os.sep}}
    meta = res["meta"]["casadi_build"]["SX"]
    t0 = time.perf_counter()
    Fj = ca.Function("F_SX_jitO0", [p], [y], fo)
    Fj(prob.p0)
    meta["jit_O0_F_compile_s"] = time.perf_counter() - t0
    res["forward"]["casadi_SX_jitO0_sim"] = tmed(lambda: Fj(prob.p0), 3, 1.0)
    print(f"CasADi SX jit -O0 of F: compile {meta['jit_O0_F_compile_s']:.1f} s, "
          f"sim {res['forward']['casadi_SX_jitO0_sim']*1e3:.2f} ms", flush=True)


def ipopt_formulation(ca, prob, built, mode, reps, record, res):
    """IPOPT with one Hessian and mu strategy, mode = (name, hessian, adaptive), on one
    graph; its solver, or None if it failed."""
    name, hessian, adaptive = mode
    try:
        t0 = time.perf_counter()
        solver, holder = build_solver(ca, prob, built["p"], built["y"], hessian=hessian, adaptive=adaptive,
                                      max_iter=prob.max_iter, fo=built["fo"], jr=built["jr"])
        t_init = time.perf_counter() - t0

        def run(stop):
            out = run_ipopt(ca, prob, solver, holder, stop)
            if stop and out["t_target"] is not None:
                return {"t_total": None, "t_target": out["t_target"], "stopped_at_target": True}
            return out

        record(name, repeat_runs(run, reps), {"graph_build_s": built["build_s"], "nlpsol_init_s": t_init,
                                              "build_s": built["build_s"] + t_init})
        return solver
    except Exception as e:  # report the failure and keep going
        print(f"  {name}: FAILED {type(e).__name__}: {e}", flush=True)
        res["formulations"][name] = {"failed": f"{type(e).__name__}: {e}"}
        return None


def best_reachable(ca, prob, handles, res, quick):
    """Tight IPOPT-GN solve, polished by TRF with the exact (AD) Jacobian; random restarts."""
    from scipy.optimize import least_squares
    solver, Jx = handles
    jac = lambda q: np.array(Jx(q))
    fun = lambda q: simulate_p(prob, q) - prob.values
    fit = lambda q: rms(simulate_p(prob, q), prob.values)

    def solve_from(x0):
        sol = solver(x0=x0, lbx=prob.plo, ubx=prob.phi, lbg=0, ubg=ca.inf)
        pf = np.array(sol["x"]).ravel()
        lsq = least_squares(fun, pf, jac=jac, bounds=(prob.plo, prob.phi), ftol=1e-15, xtol=1e-15, gtol=1e-15,
                            max_nfev=300)
        return pf, lsq.x

    pf, pp = solve_from(prob.p0)
    sv = np.linalg.svd(jac(pp), compute_uv=False)
    rank = int((sv > 1e-10 * sv[0]).sum())
    out = {"rms_ipopt_gn": fit(pf), "rms_polished": fit(pp), "p": list(map(float, pp)),
           **check_solution(prob, pp), "jac_singular_values": list(map(float, sv)),
           "jac_numerical_rank(sv>1e-10*sv0)": rank}
    rng = np.random.default_rng(0)
    ms = []
    for _ in range(0 if quick else 6):
        x0 = np.clip(prob.p0 + rng.normal(0, 0.15, prob.nk), prob.plo + 1e-3, prob.phi - 1e-3)
        a, b = solve_from(x0)
        ms.append({"rms_ipopt_gn": fit(a), "rms_polished": fit(b),
                   "max_abs_dp_vs_best": float(np.abs(b - pp).max()), **check_solution(prob, b)})
    out["restarts_sigma0.15"] = ms
    res["best"] = out
    print(f"best: IPOPT-GN {out['rms_ipopt_gn']:.6e} -> polished {out['rms_polished']:.6e}, "
          f"Jacobian rank {rank}/{prob.nk}, sv={np.array2string(sv, precision=2)}")
    for m in ms:
        print(f"  restart: {m['rms_ipopt_gn']:.6e} -> {m['rms_polished']:.6e}, max|dp|={m['max_abs_dp_vs_best']:.3f}"
              f" convex_ok={m['convex_ok']}")


# ----------------------------------------------------------------------------
# The comparison of one problem
# ----------------------------------------------------------------------------
def meta(prob, reps):
    """The run's setting and the problem's own numbers (target, start, the start's run)."""
    import scipy
    x_p0 = simulate_p(prob, prob.p0)
    return {"python": sys.version.split()[0], "numpy": np.__version__, "scipy": scipy.__version__,
            "machine": platform.platform(), "cpus": os.cpu_count(), "reps": reps,
            "target_rms": prob.tol, **prob.notes, "J_O_p0": prob.j_o(prob.p0),
            "values": list(map(float, prob.values)),
            "rms_initial_guess": rms(x_p0, prob.values),
            "p0": list(map(float, prob.p0)),
            "values_at_p0": list(map(float, x_p0))}  # forward-run parity check for other implementations


def forward_timings(prob, fw):
    """One forward run and one full FD Jacobian, plain Python and batched numpy."""
    from scipy.optimize._numdiff import approx_derivative
    p0 = prob.p0
    fw["python_scalar_sim"] = tmed(lambda: simulate_p(prob, p0), 5, 1.0)
    fw[f"python_scalar_fd_jacobian({prob.nk + 1} sims)"] = tmed(
        lambda: approx_derivative(lambda p: simulate_p(prob, p) - prob.values, p0, method="2-point"), 3, 1.0)
    fw["numpy_batch_sim_B1"] = tmed(lambda: simulate_batch(prob, p0[None, :]), 3, 1.0)
    fw[f"numpy_batch_fd_jacobian(1+{prob.nk} batched)"] = tmed(lambda: approx_derivative(
        lambda p: simulate_batch(prob, p[None, :])[0] - prob.values, p0, method="2-point",
        workers=batched_workers(prob, Tracker(prob.tol))), 3, 1.0)
    for k, v in fw.items():
        print(f"  {k:45s} {v*1e3:9.2f} ms", flush=True)
    return float(np.abs(simulate_batch(prob, p0[None, :])[0] - simulate_p(prob, p0)).max())


def recorder(prob, formulations):
    """record(name, runs, extra): one formulation's record from its runs (the first to its own end)."""
    def record(name, runs, extra=None):
        full = runs[0]
        tt = [r["t_target"] for r in runs]
        totals = [r["t_total"] for r in runs if r["t_total"] is not None]
        rec = {"runs": len(runs),
               "t_target_median_s": statistics.median(tt) if all(t is not None for t in tt) else None,
               "t_target_all_s": tt, "t_total_median_s": statistics.median(totals), "t_total_all_s": totals,
               "final_rms": rms(simulate_p(prob, full["p"]), prob.values), "p_final": list(map(float, full["p"]))}
        rec.update({k: v.item() if isinstance(v, np.generic) else v for k, v in full.items()
                    if k not in ("t_total", "t_target", "p", "p_target")})
        rec.update(check_solution(prob, full["p"]))
        if full.get("p_target") is not None:
            ct = check_solution(prob, full["p_target"])
            rec["bounds_ok_at_target"], rec["convex_ok_at_target"] = ct["bounds_ok"], ct["convex_ok"]
        rec.update(extra or {})
        formulations[name] = rec
        keys = ("nfev_sim_target", "nfev_sim", "njev", "nit", "iter_target", "iter", "return_status",
                "n_f", "n_grad_f", "n_hess_l")
        print(f"  {name:30s} t_target={fmt(rec['t_target_median_s'])} s  t_total={fmt(rec['t_total_median_s'])} s  "
              f"rms={rec['final_rms']:.5g}  bnd={rec['bounds_ok']} cvx={rec['convex_ok']}  "
              f"{ {k: rec[k] for k in keys if k in rec} }", flush=True)
    return record


def print_table(prob, res):
    """The formulations side by side, then the forward timings."""
    print(f"\n==== {prob.name}: medians over {res['meta']['reps']} run(s); target RMS < {prob.tol:g} ====")
    print(f"{'formulation':32s} {'build_s':>8s} {'t_target':>9s} {'t_total':>8s} {'rms':>11s} "
          f"{'evals to target/total':>26s} {'bnd':>3s} {'cvx':>3s}")
    for name, r in res["formulations"].items():
        if "failed" in r:
            print(f"{name:32s} FAILED: {r['failed'][:80]}")
            continue
        if "iter" in r:
            ev = f"it {r.get('iter_target') or '-'}/{r['iter']} (f{r['n_f']},g{r['n_grad_f']},H{r['n_hess_l']})"
        else:
            ev = f"sims {r.get('nfev_sim_target') or '-'}/{r['nfev_sim']}" + (
                f" it{r['nit']}" if "nit" in r else f" J{r['njev']}")
        print(f"{name:32s} {fmt(r.get('build_s')):>8s} {fmt(r['t_target_median_s']):>9s} "
              f"{fmt(r['t_total_median_s']):>8s} {r['final_rms']:11.5g} {ev:>26s} "
              f"{'ok' if r['bounds_ok'] else 'NO':>3s} {'ok' if r['convex_ok'] else 'NO':>3s}")
    print(f"\nforward run / full {prob.nk}-column Jacobian (median):")
    for k, v in res["forward"].items():
        print(f"  {k:45s} {v*1e3:9.3f} ms")


def compare(ca, prob, args):
    """Every formulation on prob (each: a full solve, then reps - 1 stopped at the target)."""
    reps = 1 if args.quick else args.reps
    res = {"name": prob.name, "meta": meta(prob, reps), "forward": {}, "formulations": {}}
    res["meta"]["casadi"] = ca.__version__
    print(f"{prob.name}: initial guess RMS = {res['meta']['rms_initial_guess']:.4e}, "
          f"J_O(p0) = {res['meta']['J_O_p0']:.6e}")
    batched = prob.channel in STATE_ROWS
    if not batched:
        print(f"  no SciPy formulations and no forward timings: the batched numpy run takes x, theta or omega, "
              f"not {prob.channel}")
    if batched and not args.only:
        res["meta"]["max_abs_diff_numpy_batch_vs_scalar"] = forward_timings(prob, res["forward"])
    record = recorder(prob, res["formulations"])
    if batched and not (args.only or args.no_scipy):
        scipy_formulations(prob, reps, args.quick, record)
    if not args.no_casadi:
        anchor = casadi_formulations(ca, prob, res, args, reps, record)
        if anchor is not None and not args.only:
            best_reachable(ca, prob, anchor, res, args.quick)
    print_table(prob, res)
    return res
