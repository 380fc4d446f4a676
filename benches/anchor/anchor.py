#!/usr/bin/env python3
"""CasADi + IPOPT anchor for kinshape's recovery problems.

Solves recovery problems with the fastest non-compiled CasADi + IPOPT
formulation, so that a bench can print kinshape's time beside an
independent solver's, measured in the same run: the recovery suite's
problem files (written by `cargo bench --bench recovery`, through
tests/common/recovery.rs's anchor_json) and the headline benchmark
recover_ks2 (built from its written definition, ks2_spec.py; `cargo bench
--bench design`). The problem and its fields: problem.py; the model:
model.py; the graph and the solver: graph.py.

Formulation: an MX graph whose RK4 block between two outputs is an SX
function run by mapaccum; IPOPT with a Gauss-Newton Hessian of the
Lagrangian (lam_f J^T J plus the constraints' exact Hessians) and the
adaptive barrier strategy; an iteration callback stops IPOPT at the first
iterate whose RMS error is under the tolerance.

Usage:  anchor.py [--reps N] [--full] [--max-iter N] [--out RESULTS.json] PROBLEM ...
PROBLEM is a problem JSON file or `recover_ks2`. Prints one line per
problem: the median time to the target over N solves, IPOPT's iterations
to the target and the final RMS error. With --full the first solve runs to
IPOPT's own termination (its final RMS is reported), the others stop at
the target. With --formulations, each problem is solved instead by every
formulation of formulations.py (SciPy least_squares and SLSQP, CasADi SX,
MX and integrator graphs with exact, L-BFGS and Gauss-Newton Hessians):
the comparison of docs/benchmark_recover_ks2.md.
"""
import argparse
import json
import statistics
import sys
import time

import numpy as np

import ks2_spec
from forward import rms, simulate_p, simulate_truth
from graph import build_graph, build_solver, run_ipopt
from problem import InputError, Problem
from tracking import repeat_runs


def load(name, max_iter):
    """A problem by its command-line name: a written benchmark or a JSON file;
    max_iter, if given, replaces its IPOPT iteration cap."""
    prob = ks2_spec.problem() if name == ks2_spec.NAME else Problem.from_file(name)
    if max_iter is not None:
        prob.max_iter = max_iter
    return prob


def solve_problem(ca, prob, reps, full):
    """Build the anchor's solver once, then solve reps times (see repeat_runs)."""
    t0 = time.perf_counter()
    p, y = build_graph(ca, prob)
    solver, holder = build_solver(ca, prob, p, y, max_iter=prob.max_iter)
    build_s = time.perf_counter() - t0
    runs = repeat_runs(lambda stop: run_ipopt(ca, prob, solver, holder, stop), reps, full)
    return build_s, runs, ca.Function("F", [p], [y])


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
        "t_target_all_s": tt, "iterations_to_target": first["iter_target"],
        "iterations_run": first["iter"], "ipopt_status": first["return_status"],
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
    print_line(rec, build_s, chk)
    return rec


def print_line(rec, build_s, chk):
    """The one line per problem that the benches show."""
    t = rec["t_target_median_s"]
    print(f"anchor {rec['name']}: t_target_s={'none' if t is None else f'{t:.4f}'} "
          f"iterations_to_target={rec['iterations_to_target']} final_rms={rec['final_rms']:.4e} "
          f"rms_truth_at_target={rec['rms_truth_at_target']:.4e} tolerance={rec['tolerance']:.1e} "
          f"constraint_min={rec['constraint_min_at_target']} build_s={build_s:.2f} "
          f"status={rec['ipopt_status']} checks={ {k: float(f'{v:.2e}') for k, v in chk.items()} }", flush=True)


def arguments():
    """The command line (see the module's docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("problems", nargs="+",
                    help="problem JSON files (written by cargo bench --bench recovery) or recover_ks2")
    ap.add_argument("--reps", type=int, default=3, help="solves per problem (median time to target)")
    ap.add_argument("--full", action="store_true", help="first solve to IPOPT's own termination")
    ap.add_argument("--max-iter", type=int, default=None,
                    help="IPOPT's iteration cap (default: 300 for problem files, IPOPT's own for recover_ks2)")
    ap.add_argument("--out", default=None, help="write every problem's record to this JSON file")
    ap.add_argument("--formulations", action="store_true",
                    help="solve by every formulation of formulations.py instead (implies --full)")
    ap.add_argument("--only", default=None, help="with --formulations: just this one, e.g. ca_MX_ipopt_gn_adaptive")
    ap.add_argument("--quick", action="store_true", help="with --formulations: 1 rep, no restarts, no x_scale variant")
    ap.add_argument("--no-jit", action="store_true", help="with --formulations: skip the CasADi MX jit variant")
    ap.add_argument("--sx-jit", action="store_true",
                    help="with --formulations: also jit-compile the unrolled SX run (gcc -O0, ~80 s)")
    ap.add_argument("--no-casadi", action="store_true", help="with --formulations: skip CasADi")
    ap.add_argument("--no-scipy", action="store_true", help="with --formulations: skip SciPy")
    args = ap.parse_args()
    if args.reps < 1:
        ap.error("--reps: expected at least 1")
    return args


def main():
    args = arguments()
    import casadi as ca
    try:
        problems = [load(name, args.max_iter) for name in args.problems]
    except (InputError, OSError, ValueError, KeyError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    if args.formulations:
        import formulations
        records = [formulations.compare(ca, prob, args) for prob in problems]
    else:
        records = []
        for prob in problems:
            build_s, runs, sim = solve_problem(ca, prob, args.reps, args.full)
            records.append(report(prob, build_s, runs, checks(prob, ca, sim), args.full))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"anchor": "casadi_ipopt_gn_adaptive", "casadi": ca.__version__,
                       "numpy": np.__version__, "python": sys.version.split()[0],
                       "problems": records}, fh, indent=1,
                      default=lambda o: o.item() if isinstance(o, np.generic) else str(o))


if __name__ == "__main__":
    main()
