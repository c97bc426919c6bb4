#!/usr/bin/env python3
"""Compare our grid solvers with hj_reachability (JAX, CPU) on the same reach-avoid problem.

Not part of the test suite (it needs `pip install jax jaxlib hj_reachability`). Usage:
    python3 scripts/compare_hj_reachability.py [--nodes 181] [--scenario scenario-1]
Prints one JSON line per solver: seconds, T at the start, and errors against the exact
Chebyshev value without obstacles (`free`) and against our 361-node sweep with obstacles.
"""
import argparse, json, math, subprocess, tempfile, time, os
import numpy as np
import jax, jax.numpy as jnp
import hj_reachability as hj

BIN = os.path.join(os.path.dirname(__file__), "..", "target", "release", "neurohjr")


def cheb_to_disc(x, y, c, r):
    a, b = np.abs(x - c[0]), np.abs(y - c[1])
    a, b = np.maximum(a, b), np.minimum(a, b)
    face = a - r
    disc = np.maximum(2 * r * r - (a - b) ** 2, 0.0)
    corner = ((a + b) - np.sqrt(disc)) / 2
    t = np.where(b <= face, face, corner)
    return np.where(a * a + b * b <= r * r, 0.0, np.maximum(t, 0.0))


class Box(hj.ControlAndDisturbanceAffineDynamics):
    def __init__(self):
        super().__init__(control_mode="min", disturbance_mode="max",
                         control_space=hj.sets.Box(jnp.array([-1.0, -1.0]), jnp.array([1.0, 1.0])),
                         disturbance_space=hj.sets.Box(jnp.zeros(1), jnp.zeros(1)))

    def open_loop_dynamics(self, state, time):
        return jnp.zeros(2)

    def control_jacobian(self, state, time):
        return jnp.eye(2)

    def disturbance_jacobian(self, state, time):
        return jnp.zeros((2, 1))


def hj_solve(s, n, horizon=90.0, dt=0.1):
    grid = hj.Grid.from_lattice_parameters_and_boundary_conditions(
        hj.sets.Box(np.array([0.0, 0.0]), np.array(s["world"], dtype=float)), (n, n))
    x, y = np.asarray(grid.states[..., 0]), np.asarray(grid.states[..., 1])
    g = np.hypot(x - s["goal"][0], y - s["goal"][1]) - s["goal_radius"]
    rd = s["obstacle_radius"] + s["safety_margin"]
    l = np.full_like(g, 1e3)
    for o in s["obstacles"]:
        l = np.minimum(l, np.hypot(x - o[0], y - o[1]) - rd)
    obstacle = jnp.asarray(-l)
    settings = hj.SolverSettings.with_accuracy(
        "very_high", hamiltonian_postprocessor=hj.solver.backwards_reachable_tube,
        value_postprocessor=lambda t, v: jnp.maximum(v, obstacle))
    times = np.linspace(0.0, -horizon, int(horizon / dt) + 1)
    v0 = jnp.maximum(jnp.asarray(g), obstacle)
    t0 = time.perf_counter()
    vals = np.asarray(hj.solve(settings, Box(), grid, times, v0, progress_bar=False))
    secs = time.perf_counter() - t0
    # First arrival: the first sample with v <= 0, interpolated linearly in time.
    T = np.full(g.shape, np.inf)
    done = np.zeros(g.shape, bool)
    for k in range(len(times)):
        hit = (vals[k] <= 0) & ~done
        if k == 0:
            T[hit] = 0.0
        else:
            a, b = vals[k - 1][hit], vals[k][hit]
            frac = np.where(a > 0, a / np.maximum(a - b, 1e-12), 0.0)
            T[hit] = -times[k - 1] + frac * dt
        done |= hit
    return T, secs, x, y  # T[i, j] at (x_i, y_j)


def ours(path, method, n):
    with tempfile.NamedTemporaryFile(suffix=".csv") as f:
        out = subprocess.run([BIN, "solve", "--scenario", path, "--method", method, "--nodes", str(n),
                              "--out", f.name], capture_output=True, text=True, check=True)
        summary = json.loads(out.stdout)
        rows = [[float(c) for c in line.split(",")] for line in open(f.name).read().split()]
    return np.array(rows).T, summary["seconds"]  # T[i, j]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=181)
    ap.add_argument("--scenario", default="scenario-1")
    a = ap.parse_args()
    d = tempfile.mkdtemp()
    sc = os.path.join(d, "s.json")
    subprocess.run([BIN, "scenario", "--builtin", a.scenario, "--out", sc], check=True)
    s = json.load(open(sc))
    free = dict(s, obstacles=[])
    fp = os.path.join(d, "free.json")
    json.dump(free, open(fp, "w"))
    ref, _ = ours(sc, "sweep", 361)
    ref = ref[::2, ::2] if a.nodes == 181 else None
    for name, solve in [("hj_reachability", None), ("levelset", "levelset"), ("sweep", "sweep")]:
        res = {}
        for tag, path, sdict in [("free", fp, free), ("obstacles", sc, s)]:
            if solve is None:
                T, secs, x, y = hj_solve(sdict, a.nodes)
            else:
                T, secs = ours(path, solve, a.nodes)
            n = a.nodes
            xs = np.linspace(0, s["world"][0], n)
            X, Y = np.meshgrid(xs, xs, indexing="ij")
            i0 = int(round(s["start"][0] / (s["world"][0] / (n - 1))))
            j0 = int(round(s["start"][1] / (s["world"][1] / (n - 1))))
            res[tag] = {"seconds": round(secs, 3), "T_start": float(T[i0, j0])}
            if tag == "free":
                e = np.abs(T - cheb_to_disc(X, Y, s["goal"], s["goal_radius"]))
                res[tag].update(max_err=float(e.max()), mean_err=float(e.mean()))
            elif ref is not None:
                m = np.isfinite(T) & np.isfinite(ref)
                e = np.abs(T - ref)[m]
                res[tag].update(vs_sweep361_mean=float(e.mean()), vs_sweep361_max=float(e.max()),
                                finite_mismatch=int((np.isfinite(T) != np.isfinite(ref)).sum()))
        print(json.dumps({"solver": name, "nodes": a.nodes, "scenario": a.scenario, **res}))


if __name__ == "__main__":
    main()
