"""Where a solve first gets within the tolerance: the tracker every
formulation reports its iterates to (IPOPT's through ipopt_callback.py),
and the repeated solves whose median time the anchor reports."""

import time

import numpy as np


class TargetReached(Exception):
    """Raised from a SciPy objective to stop the solver at the target."""


class Tracker:
    """Counts simulations, records the first time, iteration and point with
    RMS under the tolerance; asks the solver to stop there if `stop`."""

    def __init__(self, tol, stop=False):
        self.tol, self.stop = tol, stop
        self.t0 = time.perf_counter()
        self.nfev = 0
        self.t_target = self.nfev_target = self.it_target = self.p_target = None

    def note(self, p, rms_now, it=None):
        """True when the solver should stop: the first iterate within the tolerance, if asked."""
        if self.t_target is None and rms_now < self.tol:
            self.t_target = time.perf_counter() - self.t0
            self.nfev_target = self.nfev
            self.it_target = it
            self.p_target = np.array(p, float)
            return self.stop
        return False


def repeat_runs(run, reps, full=True):
    """reps solves on the same deterministic path, the first to the solver's
    own termination when `full` (else stopped at the target), the others
    stopped at the target; if it is never reached, all run to the end."""
    runs = [run(not full)]
    runs += [run(runs[0]["t_target"] is not None) for _ in range(reps - 1)]
    return runs
