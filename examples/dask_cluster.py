"""Knee loads for a whole multi-trial data set on a dask cluster.

A synthetic data set of many trials of a leg swinging (hip and knee flexing, the foot
following) for the lower-limb preset, chunked over trials and generated inside the workers;
static optimisation estimates the muscle forces, and inverse dynamics with them gives the knee
joint force on the tibia as compression and shear, for every sample of every trial. Nothing
is computed until the peak values are asked for; each chunk of trials then runs in one worker
as two batched calls.

    pip install 'jointload[dask]'
    python examples/dask_cluster.py                              # a local cluster of 2 processes
    python examples/dask_cluster.py --scheduler tcp://host:8786  # a running cluster

With --scheduler the same code runs on that cluster's workers (each needs jointload and dask
installed, `pip install 'jointload[dask]'`; they receive the chain pickled). Without it, a
`LocalCluster` of worker processes is started on this machine and closed at the end.
"""

from __future__ import annotations

import argparse
import time

import dask.array as da
import numpy as np
import xarray as xr
from distributed import Client, LocalCluster

import jointload as jl

# Per trial: hip amplitude (rad), knee amplitude (rad), frequency (Hz).
PARAMETERS = (("hip", 0.3, 0.6), ("knee", 0.5, 1.2), ("frequency", 0.8, 1.2))


def swing(p: np.ndarray, *, t: np.ndarray, order: int) -> np.ndarray:
    """The absolute link angles (order 0) or their derivatives (1, 2) of the trials `p`
    (k, 3), at times `t` (T,): (k, T, 3). Each angle is c + sum of a sin(w t + phase)."""
    hip, knee, f = (p[:, i, None] for i in range(3))
    w = 2 * np.pi * f
    wt = w * t
    # Terms (constant, [(amplitude, phase)...]) of thigh, shank and foot angles.
    terms = [
        (-np.pi / 2, [(hip, 0.0)]),
        (-np.pi / 2 - knee / 2, [(hip, 0.0), (-knee / 2, -np.pi / 2)]),
        (-knee / 2, [(hip, 0.0), (-knee / 2, -np.pi / 2), (0.15, 0.5)]),
    ]
    out = np.empty(p.shape[:1] + t.shape + (3,))
    for i, (c, parts) in enumerate(terms):
        # d^k/dt^k of a sin(wt + phase) = a w^k sin(wt + phase + k pi / 2).
        value = sum(a * w**order * np.sin(wt + phase + order * np.pi / 2) for a, phase in parts)
        out[..., i] = value + (c if order == 0 else 0.0)
    return out


def data_set(n_trials: int, n_samples: int, trials_per_chunk: int, rate: float, seed: int = 0) -> xr.Dataset:
    """theta, theta_dot and theta_ddot (trial, time, link), dask-backed, chunked over trials.
    Only the trials' three parameters are sent to the workers; the samples are made there."""
    rng = np.random.default_rng(seed)
    p = np.column_stack([rng.uniform(lo, hi, n_trials) for _, lo, hi in PARAMETERS])
    params = da.from_array(p, chunks=(trials_per_chunk, 3))
    t = np.arange(n_samples) / rate
    chunks = (params.chunks[0], (n_samples,), (3,))
    arrays = {
        name: da.map_blocks(swing, params, t=t, order=order, chunks=chunks, new_axis=1, dtype=np.float64)
        for order, name in enumerate(("theta", "theta_dot", "theta_ddot"))
    }
    coords = {"trial": np.arange(n_trials), "time": t}
    return xr.Dataset({k: (("trial", "time", "link"), v) for k, v in arrays.items()}, coords=coords)


def knee_loads(chain: jl.Chain, motion: xr.Dataset) -> xr.Dataset:
    """Muscle forces by static optimisation, then the joint loads with them (lazy)."""
    so = jl.xarray.static_optimization(chain, motion, reserves=[20.0, 20.0, 20.0])
    loads = jl.xarray.inverse_dynamics(
        chain, motion, muscle_forces=so.muscle_forces, outputs=("joint_torque", "joint_force"), link_frame="distal"
    )
    return xr.Dataset(
        {
            "knee_torque": loads.joint_torque.sel(joint="knee", drop=True),
            "knee_compression": loads.joint_force_in_link_frame.sel(joint="knee", component="compression", drop=True),
            "knee_shear": loads.joint_force_in_link_frame.sel(joint="knee", component="shear", drop=True),
            "optimal": so.status == "optimal",
        }
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheduler", help="address of a running dask scheduler, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes (without --scheduler)")
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--samples", type=int, default=5000, help="samples per trial")
    parser.add_argument("--trials-per-chunk", type=int, default=20)
    parser.add_argument("--rate", type=float, default=1000.0, help="sampling rate, Hz")
    args = parser.parse_args()

    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        print(f"dask: {client}")
        chain = jl.models.lower_limb(body_mass=75.0, height=1.78)
        motion = data_set(args.trials, args.samples, args.trials_per_chunk, args.rate)
        knee = knee_loads(chain, motion)
        peaks = xr.Dataset(
            {
                "peak_torque": abs(knee.knee_torque).max("time"),
                "peak_compression": knee.knee_compression.max("time"),
                "peak_shear": abs(knee.knee_shear).max("time"),
                "optimal_fraction": knee.optimal.mean("time"),
            }
        )
        start = time.perf_counter()
        peaks = client.compute(peaks).result()
        took = time.perf_counter() - start
        n = args.trials * args.samples
        body_weight = 75.0 * 9.81
        print(f"{n:,} samples ({args.trials} trials x {args.samples}) in {took:.2f} s: {n / took / 1e6:.2f} M samples/s")
        print("trial  peak |knee torque| (N m)  peak compression (BW)  peak |shear| (BW)  optimal samples")
        for i in range(min(args.trials, 8)):
            row = peaks.isel(trial=i)
            print(
                f"{i:5d}  {float(row.peak_torque):24.1f}  {float(row.peak_compression) / body_weight:21.2f}"
                f"  {float(row.peak_shear) / body_weight:17.2f}  {float(row.optimal_fraction):15.1%}"
            )
        compression = peaks.peak_compression / body_weight
        print(
            f"over all {args.trials} trials: peak compression {float(compression.min()):.2f} to "
            f"{float(compression.max()):.2f} BW"
        )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


if __name__ == "__main__":
    main()
