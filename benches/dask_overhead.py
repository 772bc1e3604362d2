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
import platform
import time

import numpy as np

import jointload as jl

OUTPUTS = ("joint_torque", "joint_force")


def chain3() -> jl.Chain:
    return jl.Chain(
        links=[
            jl.Link("thigh", length=0.451, mass=6.85, com=(0.195, 0.012), inertia=0.145),
            jl.Link("shank", length=0.406, mass=2.86, com=(0.176, -0.008), inertia=0.043),
            jl.Link("foot", length=0.162, mass=1.00, com=(0.05, 0.02), inertia=0.020),
        ]
    )


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        gc.collect()
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10**7)
    parser.add_argument("--chunk", type=int, default=10**6)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-gather", action="store_true", help="skip timing the gather of the outputs")
    args = parser.parse_args()
    n_samples, chain = args.samples, chain3()
    print(f"machine: {cpu_name()}, {os.cpu_count()} logical CPUs; jointload {jl.__version__}")
    print(f"N = {n_samples:,} samples, n = 3 links, outputs={OUTPUTS}, chunks of {args.chunk:,}")

    # In-process: one call on numpy arrays.
    rng = np.random.default_rng(0)
    theta, theta_dot, theta_ddot = (rng.uniform(-3.0, 3.0, (n_samples, 3)) for _ in range(3))

    def in_process(threads: int | None) -> None:
        res = chain.inverse_dynamics(theta, theta_dot, theta_ddot, outputs=OUTPUTS, threads=threads)
        del res

    t_all = best(lambda: in_process(None), args.repeat)
    t_one = best(lambda: in_process(1), args.repeat)
    del theta, theta_dot, theta_ddot
    gc.collect()

    # The dask path.
    import dask.array as da
    import xarray as xr
    from distributed import Client, LocalCluster, futures_of, wait

    with LocalCluster(
        n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as cluster, Client(cluster) as client:
        gen = da.random.default_rng(0)
        lazy = [
            xr.DataArray(gen.uniform(-3.0, 3.0, size=(n_samples, 3), chunks=(args.chunk, 3)), dims=("time", "link"))
            for _ in range(3)
        ]
        lazy = [client.persist(a) for a in lazy]
        wait([f for a in lazy for f in futures_of(a)])

        def on_cluster() -> None:
            ds = jl.xarray.inverse_dynamics(chain, *lazy, outputs=OUTPUTS)
            held = client.persist(ds)
            wait(futures_of(held))
            del held

        t_dask = best(on_cluster, args.repeat)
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

    rate = lambda t: n_samples / t / 1e6  # noqa: E731
    print()
    print("| path | s | M samples/s | ns per sample |")
    print("|---|---:|---:|---:|")
    print(f"| in-process, one call, all cores | {t_all:.3f} | {rate(t_all):.1f} | {t_all / n_samples * 1e9:.1f} |")
    print(f"| in-process, one call, 1 thread | {t_one:.3f} | {rate(t_one):.1f} | {t_one / n_samples * 1e9:.1f} |")
    print(
        f"| dask, {args.workers} worker processes x 1 thread, {threads} jointload thread(s) per chunk "
        f"| {t_dask:.3f} | {rate(t_dask):.1f} | {t_dask / n_samples * 1e9:.1f} |"
    )
    if t_gather is not None:
        print(f"| (gathering both outputs into this process, after) | {t_gather:.3f} | | |")
    print()
    print(f"overhead of the dask path over one in-process call on all cores: {t_dask / t_all - 1:+.1%} (target <= +20 %)")
    print(f"dask path against one in-process thread: {t_one / t_dask:.2f}x faster")


if __name__ == "__main__":
    main()
