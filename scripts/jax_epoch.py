#!/usr/bin/env python3
"""The JAX reference for `neurohjr bench --only pinn_epoch_13000`: one full-batch epoch of the
same network and losses, jit-compiled on the CPU, timed warm.

Not part of the test suite (it needs `pip install jax jaxlib`). Usage:
    python3 scripts/jax_epoch.py [--points 13000] [--runs 9] [--threads N]
Network (P_x, P_y) -> 3 x 128 tanh -> control head (2, tanh) and value head (1, linear), inputs
scaled by 2/W - 1; loss L_PDE + L_value + L_obstacle + L_goal as in `src/pinn/loss.rs`, with
grad V w.r.t. the input by true second-order autodiff (jax.grad inside the loss), Adam (lr 1e-3).
The points are uniform in the 45 m world with random targets: the timing depends on the shapes
only. Prints one JSON line like the bench: {"bench": "jax_epoch_13000", "median_ms": ...}.
"""
import argparse, json, os, time

ap = argparse.ArgumentParser()
ap.add_argument("--points", type=int, default=13000)
ap.add_argument("--runs", type=int, default=9)
ap.add_argument("--threads", type=int, default=0, help="pin XLA to N threads (0: all)")
args = ap.parse_args()
if args.threads:
    os.environ["XLA_FLAGS"] = (
        f"--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads={args.threads}")
    os.sched_setaffinity(0, set(range(args.threads)))

import jax, jax.numpy as jnp
import numpy as np

W, RD, DT, H, DEPTH = 45.0, 3.0, 0.1, 128, 3


def init(key):
    params, d_in = [], 2
    for _ in range(DEPTH):
        key, k = jax.random.split(key)
        a = (6.0 / (d_in + H)) ** 0.5
        params.append((jax.random.uniform(k, (d_in, H), minval=-a, maxval=a), jnp.zeros(H)))
        d_in = H
    for d_out in (2, 1):
        key, k = jax.random.split(key)
        a = (6.0 / (H + d_out)) ** 0.5
        params.append((jax.random.uniform(k, (H, d_out), minval=-a, maxval=a), jnp.zeros(d_out)))
    return params


def net(params, p):
    h = p * (2.0 / W) - 1.0
    for w, b in params[:DEPTH]:
        h = jnp.tanh(h @ w + b)
    (wc, bc), (wv, bv) = params[DEPTH], params[DEPTH + 1]
    return jnp.tanh(h @ wc + bc), (h @ wv + bv)[0]


def loss(params, p, v_true, r_goal, nearest):
    u, v = jax.vmap(lambda q: net(params, q))(p)
    gv = jax.vmap(jax.grad(lambda q: net(params, q)[1]))(p)
    pde = jnp.mean(jnp.sum(gv * u, axis=1) ** 2)
    value = jnp.mean((v - v_true) ** 2)
    d = jnp.sqrt(jnp.sum((p + DT * u - nearest) ** 2, axis=1) + 1e-12)
    obstacle = jnp.mean(jnp.maximum(RD - d, 0.0) ** 2)
    goal = -jnp.mean(jnp.sum(u * r_goal, axis=1))
    return pde + value + obstacle + goal


@jax.jit
def step(params, m, s, t, batch):
    g = jax.grad(loss)(params, *batch)
    b1, b2, eps, lr = 0.9, 0.999, 1e-8, 1e-3
    m = jax.tree_util.tree_map(lambda m, g: b1 * m + (1 - b1) * g, m, g)
    s = jax.tree_util.tree_map(lambda s, g: b2 * s + (1 - b2) * g * g, s, g)
    mh = jax.tree_util.tree_map(lambda m: m / (1 - b1 ** t), m)
    sh = jax.tree_util.tree_map(lambda s: s / (1 - b2 ** t), s)
    params = jax.tree_util.tree_map(lambda p, m, s: p - lr * m / (jnp.sqrt(s) + eps), params, mh, sh)
    return params, m, s


rng = np.random.default_rng(0)
n = args.points
p = jnp.asarray(rng.uniform(0, W, (n, 2)), jnp.float32)
v_true = jnp.asarray(rng.uniform(-3, 10, n), jnp.float32)
r = rng.normal(size=(n, 2))
r_goal = jnp.asarray(r / np.linalg.norm(r, axis=1, keepdims=True), jnp.float32)
nearest = jnp.asarray(rng.uniform(0, W, (n, 2)), jnp.float32)
batch = (p, v_true, r_goal, nearest)
params = init(jax.random.PRNGKey(0))
m = jax.tree_util.tree_map(jnp.zeros_like, params)
s = jax.tree_util.tree_map(jnp.zeros_like, params)
params, m, s = step(params, m, s, 1.0, batch)
jax.block_until_ready(params)
times = []
for k in range(args.runs):
    t0 = time.perf_counter()
    params, m, s = step(params, m, s, float(k + 2), batch)
    jax.block_until_ready(params)
    times.append((time.perf_counter() - t0) * 1e3)
times.sort()
print(json.dumps({"bench": f"jax_epoch_{n}", "median_ms": times[len(times) // 2],
                  "min_ms": times[0], "runs": args.runs, "jax": jax.__version__,
                  "threads": args.threads or os.cpu_count()}))
