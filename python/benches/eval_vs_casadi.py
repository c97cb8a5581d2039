"""Batched evaluation of the winged cone's f and G from Python: dynsurf's Model.eval on a
stack of points against CasADi's Function.map over the same points (the anchor's
construction: y = [V, h_dot], y''' = f(x) + G(x) u, nominal parameters baked in).

Run in a venv holding a release build of the package and casadi:
    pip install ./python casadi && python python/benches/eval_vs_casadi.py [N]
Prints the median of 7 runs of each, alternating, and the ratio.
"""
import importlib.util
import pathlib
import statistics
import sys
import time

import casadi as ca
import numpy as np

import dynsurf

ANCHOR = pathlib.Path(__file__).resolve().parents[3] / "shared" / "anchors" / "casadi_fg.py"


def casadi_fg():
    spec = importlib.util.spec_from_file_location("anchor", ANCHOR)
    anchor = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(anchor)
    x, u = ca.SX.sym("x", 7), ca.SX.sym("u", 2)
    F = ca.vertcat(*anchor.field([x[i] for i in range(7)], u, ca.sin, ca.cos, ca.exp))
    F0 = ca.substitute(F, u, ca.DM.zeros(2))
    rows = []
    for y in (x[0], x[0] * ca.sin(x[1])):
        d1 = ca.jtimes(y, x, F0)
        d2 = ca.jtimes(d1, x, F0)
        rows.append(ca.jtimes(d2, x, F))
    y3 = ca.vertcat(*rows)
    return ca.Function("fG", [x], [ca.substitute(y3, u, ca.DM.zeros(2)), ca.jacobian(y3, u)], {"cse": True})


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    wc = dynsurf.Model.builtin("winged_cone")
    rng = np.random.default_rng(1)
    lo = np.array([e[0] for e in wc.envelope])
    hi = np.array([e[1] for e in wc.envelope])
    X = lo + (hi - lo) * rng.random((n, 7))
    X[:, 5] = np.minimum(X[:, 5], 0.95)  # the anchor's thrust branch (beta < 1)
    mapped = casadi_fg().map(n)
    XT = ca.DM(X.T)
    # Same values (the anchor bakes in nominal parameters).
    f_c, G_c = mapped(XT)
    out = wc.eval("f_g", X)
    np.testing.assert_allclose(out["f"], np.array(f_c).T, rtol=1e-9)
    ours, theirs = [], []
    for _ in range(7):
        t0 = time.perf_counter()
        wc.eval("f_g", X)
        ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        mapped(XT)
        theirs.append(time.perf_counter() - t0)
    a, b = statistics.median(ours), statistics.median(theirs)
    print(f"{n} points of f and G: dynsurf Model.eval {a * 1e3:.1f} ms, casadi {ca.__version__} "
          f"Function.map {b * 1e3:.1f} ms (medians of 7), ratio {a / b:.2f}")


if __name__ == "__main__":
    main()
