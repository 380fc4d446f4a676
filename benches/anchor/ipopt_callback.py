"""The IPOPT iteration callback of every IPOPT formulation (graph.py):
the RMS from f = ½Σr² at each iteration, handed to the caller's tracker
(tracking.py), which may stop IPOPT at the first iterate within the tolerance."""

import math

import numpy as np


def make_callback(ca, holder, nx, ng, nout):
    """IPOPT iteration callback: RMS from f (= 1/2 sum r^2); stops IPOPT at the target if asked."""
    class IterCB(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.construct("itercb", {})

        def get_n_in(self):
            return ca.nlpsol_n_out()

        def get_n_out(self):
            return 1

        def get_name_in(self, i):
            return ca.nlpsol_out(i)

        def get_name_out(self, i):
            return "ret"

        def get_sparsity_in(self, i):
            n = ca.nlpsol_out(i)
            if n == "f":
                return ca.Sparsity.dense(1)
            if n in ("x", "lam_x"):
                return ca.Sparsity.dense(nx)
            if n in ("g", "lam_g"):
                return ca.Sparsity.dense(ng)
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            tr = holder["tr"]
            holder["it"] += 1
            f = float(arg[1])
            stop = tr.note(np.array(arg[0]).ravel(), math.sqrt(2.0 * f / nout), holder["it"])
            return [1 if stop else 0]

    return IterCB()
