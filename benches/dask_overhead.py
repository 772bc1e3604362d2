#!/usr/bin/env python3
"""The cost of the dask path: jointload.xarray on a local dask cluster against one in-process call.

N samples (default 10^7) of a 3-link chain (fixed base, no muscles or contacts, the chain of
the README's performance table), inverse dynamics, totals only
(``outputs=("joint_torque", "joint_force")``: 3 inputs and 4 outputs of N x 3 doubles each,
720 MB in and 720 MB out at 10^7; the other outputs would triple what each side holds).

* ``in-process``: ``chain.inverse_dynamics(theta, theta_dot, theta_ddot, outputs=...)`` on
  C-ordered numpy arrays, all cores (``threads=None``), and on one thread for reference; a
  fresh result each time.
* ``dask``: ``jl.xarray.inverse_dynamics`` on the same kind of inputs as dask-backed
  DataArrays in chunks of ``--chunk`` samples (default 10^6), on a
  ``LocalCluster(processes=True)`` of ``--workers`` single-threaded workers (default 2, one
  per core here), ``threads="auto"`` (one jointload thread per chunk). The inputs are
  generated in the workers (``dask.array.random``) and persisted there before timing, so the
  scheduler never ships them; the time is from submitting the graph until every chunk of both
  outputs is computed and held by the workers (``persist`` + ``wait``), as when the results
  are reduced or written out by the workers. Gathering every output back into this process
  is timed separately (informative: a copy of 720 MB over the cluster's sockets).

Reported: seconds (best of ``--repeat``), throughput in million samples per second, and the
overhead of the dask path over the in-process call with the same number of cores,
``dask / in-process - 1``; the target is at most 20 % at 10^7 samples. Not a test: run it by
hand, ``python benches/dask_overhead.py`` (``pip install '.[dask]'``).
"""

from __future__ import annotations

import argparse
import gc
import logging
import os
import time

import numpy as np

import jointload as jl
from compare import cpu_model  # the peer-comparison script beside this one names the machine the same way

OUTPUTS = ("joint_torque", "joint_force")


def chain3() -> jl.Chain:
    return jl.Chain(
        links=[
            jl.Link("thigh", length=0.451, mass=6.85, com=(0.195, 0.012), inertia=0.145),
            jl.Link("shank", length=0.406, mass=2.86, com=(0.176, -0.008), inertia=0.043),
            jl.Link("foot", length=0.162, mass=1.00, com=(0.05, 0.02), inertia=0.020),
        ]
    )


def take(block: np.ndarray, k: int) -> np.ndarray:
    """Input k of a generated chunk (samples, 3 inputs, 3 links), C-ordered."""
    return np.ascontiguousarray(block[:, k, :])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10**7)
    parser.add_argument("--chunk", type=int, default=10**6)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-gather", action="store_true", help="skip timing the gather of the outputs")
    args = parser.parse_args()
    n_samples, chain = args.samples, chain3()
    print(f"machine: {cpu_model()}, {os.cpu_count()} logical CPUs; jointload {jl.__version__}")
    print(f"N = {n_samples:,} samples, n = 3 links, outputs={OUTPUTS}, chunks of {args.chunk:,}")

    # In-process inputs (one call on numpy arrays) and the cluster's (generated there) live side
    # by side, so that the rounds of every path interleave: the machine's slow drifts (other
    # processes) hit each path alike. Best of --repeat rounds.
    rng = np.random.default_rng(0)
    theta, theta_dot, theta_ddot = (rng.uniform(-3.0, 3.0, (n_samples, 3)) for _ in range(3))

    import dask.array as da
    import xarray as xr
    from distributed import Client, LocalCluster, futures_of, wait

    with LocalCluster(
        n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as cluster, Client(cluster) as client:
        # One generating task per chunk makes that chunk's three inputs, so that they live on the
        # worker that will use them (as when a worker loads its trials from a file): the
        # inverse-dynamics tasks then read local data only.
        gen = da.random.default_rng(0)
        stacked = gen.uniform(-3.0, 3.0, size=(n_samples, 3, 3), chunks=(args.chunk, 3, 3))
        raw = [stacked.map_blocks(take, k, drop_axis=1, dtype=np.float64) for k in range(3)]
        raw = list(client.persist(raw))
        wait([f for a in raw for f in futures_of(a)])
        del stacked
        lazy = [xr.DataArray(a, dims=("time", "link")) for a in raw]

        def in_process(threads: int | None) -> None:
            res = chain.inverse_dynamics(theta, theta_dot, theta_ddot, outputs=OUTPUTS, threads=threads)
            del res

        def on_cluster() -> None:
            ds = jl.xarray.inverse_dynamics(chain, *lazy, outputs=OUTPUTS)
            held = client.persist(ds)
            wait(futures_of(held))
            del held

        import dask

        blocks = [a.to_delayed().ravel() for a in raw]  # each input's chunks, in order

        def plain_dask() -> None:
            # The same per-chunk calls without xarray: one dask task per chunk, holding both
            # outputs (the same memory as the xarray path holds).
            tasks = [dask.delayed(both)(a, b, c, chain) for a, b, c in zip(*blocks)]
            held = client.persist(tasks)
            wait(held)
            del held

        paths = {
            "all": lambda: in_process(None),
            "one": lambda: in_process(1),
            "dask": on_cluster,
            "plain": plain_dask,
        }
        times: dict[str, list[float]] = {k: [] for k in paths}
        for _ in range(args.repeat):
            for name, fn in paths.items():
                gc.collect()
                time.sleep(1.0)  # the cluster frees the previous round's outputs
                start = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - start)
        t = {k: min(v) for k, v in times.items()}
        ds = jl.xarray.inverse_dynamics(chain, *lazy, outputs=OUTPUTS)
        threads = ds.attrs["threads"]
        t_gather = None
        if not args.no_gather:
            held = client.persist(ds)
            wait(futures_of(held))
            start = time.perf_counter()
            held.compute()
            t_gather = time.perf_counter() - start
            del held

    def row(label: str, seconds: float) -> str:
        return f"| {label} | {seconds:.3f} | {n_samples / seconds / 1e6:.1f} | {seconds / n_samples * 1e9:.1f} |"

    print()
    print(f"best of {args.repeat} interleaved rounds")
    print("| path | s | M samples/s | ns per sample |")
    print("|---|---:|---:|---:|")
    print(row("in-process, one call, all cores", t["all"]))
    print(row("in-process, one call, 1 thread", t["one"]))
    workers = f"{args.workers} worker processes x 1 thread"
    print(row(f"jl.xarray on dask, {workers}, {threads} jointload thread(s) per chunk", t["dask"]))
    print(row(f"bare dask tasks of the same calls (no xarray), {workers}", t["plain"]))
    if t_gather is not None:
        print(f"| (gathering both outputs into this process, after) | {t_gather:.3f} | | |")
    print()
    print(f"overhead of the dask path over one in-process call on all cores: {t['dask'] / t['all'] - 1:+.1%} (target <= +20 %)")
    print(f"overhead of the dask path over one in-process call on one thread: {t['dask'] / t['one'] - 1:+.1%}")
    print(f"jl.xarray over bare dask tasks: {t['dask'] / t['plain'] - 1:+.1%}")


def both(
    theta: np.ndarray, theta_dot: np.ndarray, theta_ddot: np.ndarray, chain: jl.Chain
) -> tuple[np.ndarray, np.ndarray]:
    res = chain.inverse_dynamics(theta, theta_dot, theta_ddot, outputs=OUTPUTS, threads=1)
    return res.joint_torque, res.joint_force


if __name__ == "__main__":
    main()
