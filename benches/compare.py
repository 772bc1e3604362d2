#!/usr/bin/env python3
"""Side-by-side benchmark of jointload against Pinocchio, MuJoCo, numpy and the memory floor.

One process, the same chains and the same seeded states for every tool (the project's performance targets, listed at the end of each report):

1. Chains: serial planar chains of n links (fixed base, gravity (0, -9.81)), realistic
   non-slender links (centre of mass off the link axis), built from a seed.
2. Agreement first: on a subset of samples, jointload's joint_torque must equal Pinocchio's
   ``rnea`` and MuJoCo's ``mj_inverse`` to ``--rtol`` (default 1e-9, relative to the largest
   torque), its joint_force must equal Pinocchio's transmitted joint forces, and the numpy
   implementation below must equal jointload (torques and forces).  Any disagreement aborts.
3. Timing, ns per sample, best of ``--repeats``, rounds interleaved across tools so that slow
   drifts of the machine hit every tool alike:

   * ``jointload 1t`` / ``jointload 2t``: ``chain.inverse_dynamics(theta, theta_dot,
     theta_ddot, threads=1|2, outputs=("joint_torque", "joint_force"))`` from C-ordered
     (N, n) float64 inputs, then reading ``.joint_torque`` and ``.joint_force`` (totals
     only; builds without ``outputs=`` compute every output);
   * ``jl 1t out=`` / ``jl 2t out=``: the same call writing into preallocated, already-touched
     output arrays (``out={"joint_torque": ..., "joint_force": ...}``), as a loop over many
     batches would, and as the Rust bench does;
   * ``jl 1t all outputs`` (informative): the default call, every inverse-dynamics output;
   * ``rust 1t`` / ``rust 2t``: the Rust kernel alone, ``examples/profile_totals`` (built with
     ``cargo build --release`` unless ``--no-rust``), run as a subprocess right after the
     Python timings of that n, on the same CPU: kinematics-only chains of the same n from its
     own seed (the cost does not depend on the values), the same N, outputs preallocated;
   * ``pin batched 1t``: ``pin.rneaInParallel(1, pool, q, v, a, tau)`` on (n × N)
     column-major matrices (the transposes of C-ordered (N, n) arrays, so no copy), torques
     only;
   * ``pin rnea loop``: ``pin.rnea`` per sample in a Python loop (a subsample);
   * ``mujoco loop``: ``mj_inverse`` per sample in a Python loop (a subsample);
   * ``numpy``: the same O(n) sums vectorised over samples (``numpy_inverse_dynamics``);
   * ``floor``: ``np.copyto(out, inp)`` of 3n doubles per sample into a preallocated,
     already-touched buffer (3n doubles read, 3n written: the bytes the problem must move);
   * ``floor+alloc`` (informative): ``inp.copy()``, the same copy into a freshly allocated
     array, i.e. including the page faults every API that returns new arrays pays.

4. Mass matrix and forward dynamics (``--dynamics-only`` runs this section alone,
   ``--no-dynamics`` leaves it out; n from ``--dyn-n``, default 3, 6, 12, 24, 48).  The same
   chains; theta and theta_dot as above, and joint torques tau = jointload's inverse dynamics
   of the seeded accelerations, so the accelerations to recover are known.  Agreement first,
   on ``--check`` samples: jointload's ``forward_dynamics`` against Pinocchio's ``aba``
   (relative accelerations; absolute theta_ddot = their cumulative sums) to ``--rtol``, and
   against the seeded accelerations (the round trip through inverse dynamics);
   ``mass_matrix(coordinates="relative")`` against ``crba`` and against T^T M T of the
   absolute matrix; ``abaInParallel`` (in-place output) against ``aba``; threads=2 against
   threads=1, bit for bit.  Timed, ns per sample, one thread, rounds interleaved as above:

   * ``jl fd 1t``: ``chain.forward_dynamics(theta, theta_dot, joint_torque=tau, threads=1)``
     from C-ordered (N, n) inputs, reading ``.theta_ddot`` (a fresh (N, n) result);
   * ``jl M 1t``: ``chain.mass_matrix(theta, threads=1)`` (absolute angles, a fresh (N, n, n)
     result; fewer samples where N n^2 doubles would exceed ``--max-gb``);
   * ``pin aba batched 1t``: ``pin.abaInParallel(1, pool, q, v, tau, a)`` on (n × N)
     column-major matrices (transposes of C-ordered (N, n) arrays), writing into a
     preallocated, already-touched ``a``;
   * ``pin aba loop`` / ``pin crba loop`` (informative): ``pin.aba`` / ``pin.crba`` per
     sample in a Python loop (a subsample).

   The report (stdout and ``benches/out/dynamics.md``; ``--plot``: ``dynamics.png``) gives the
   ratios Pinocchio / jointload for forward dynamics, the mass matrix and the two together,
   assesses "mass matrix + forward dynamics ≥ 10× faster per sample than abaInParallel with
   one thread for n = 3..12", and fits the log-log slope of jointload's time against n.

Angles: jointload takes ABSOLUTE link angles theta_i (from the world X axis); Pinocchio and
MuJoCo take relative joint angles q_k = theta_k - theta_(k-1) (theta_0 = 0), and likewise for
the velocities and accelerations.

Threads and pinning: unless ``--no-pin``, every single-thread timing (everything except
``jointload 2t``) runs with the process's main thread pinned to CPU ``--cpu`` (default 0)
with ``os.sched_setaffinity``, the same as ``taskset -c 0``; ``jointload 2t`` runs with the
full affinity mask.  jointload's 2-thread pool is created by a warm-up call before any
pinning, so its workers are never confined to one core.  Do not run two benchmarks at once.

Sample counts: jointload and the floor use ``--samples`` (default 10^6) unless that would
exceed ``--max-gb`` of arrays; the slower peers use fewer samples at large n (always far
more than fits in cache for the batched tools); every count used is printed.

Outputs: a markdown table on stdout and in ``benches/out/compare.md``; with ``--plot`` (and
matplotlib installed) a log-log scaling plot in ``benches/out/scaling.png``.

Run from the repository root, e.g.::

    python benches/compare.py --quick          # N = 10^4, n in {3, 12}: a smoke run
    python benches/compare.py --plot           # the full run (several minutes)
    python benches/compare.py --dynamics-only  # mass matrix and forward dynamics only

Dependencies: ``benches/compare-requirements.txt`` (pin, mujoco, numpy, matplotlib) and
jointload itself (``pip install .`` from the repository root builds the release wheel).
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

GRAVITY = (0.0, -9.81)
TOTALS: dict = {}  # keyword arguments of a totals-only jointload call (set in main)
OUT_OK = False  # whether this jointload has out= (set in main)
DEFAULT_NS = (2, 3, 6, 12, 24, 48, 96)
QUICK_NS = (3, 12)
DYN_NS = (3, 6, 12, 24, 48)  # mass matrix and forward dynamics
QUICK_DYN_NS = (3, 12)
DYN_TARGET_NS = range(3, 13)  # target: >= 10x abaInParallel for n = 3..12
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def die(msg: str) -> None:
    print(f"\ncompare.py: ERROR: {msg}", file=sys.stderr)
    sys.exit(1)


# --------------------------------------------------------------------------------------
# Model and states
# --------------------------------------------------------------------------------------


@dataclass
class ChainParams:
    """Link parameters of one planar chain (arrays of length n)."""

    length: np.ndarray
    mass: np.ndarray
    com_x: np.ndarray  # centre of mass in the link frame (x along the link)
    com_y: np.ndarray  # off-axis component: non-slender links
    inertia: np.ndarray  # about the centre of mass

    @property
    def n(self) -> int:
        return len(self.length)


def make_chain(n: int, seed: int) -> ChainParams:
    rng = np.random.default_rng([seed, n, 1])
    length = rng.uniform(0.2, 0.5, n)
    mass = rng.uniform(0.5, 5.0, n)
    com_x = rng.uniform(0.3, 0.6, n) * length
    com_y = rng.uniform(-0.15, 0.15, n) * length
    inertia = mass * length**2 * rng.uniform(0.02, 0.12, n)
    return ChainParams(length, mass, com_x, com_y, inertia)


def make_states(n: int, n_samples: int, seed: int) -> np.ndarray:
    """(3, N, n) float64: absolute theta, theta_dot, theta_ddot; each X[j] is C-ordered (N, n)."""
    rng = np.random.default_rng([seed, n, 2])
    x = np.empty((3, n_samples, n))
    x[0] = rng.uniform(-math.pi, math.pi, (n_samples, n))
    rng.standard_normal(out=x[1])
    x[1] *= 3.0  # rad/s
    rng.standard_normal(out=x[2])
    x[2] *= 20.0  # rad/s^2
    return x


def to_relative(a: np.ndarray) -> np.ndarray:
    """Absolute link quantities (N, n) -> relative joint quantities q_k = a_k - a_(k-1)."""
    q = np.empty_like(a)
    q[:, 0] = a[:, 0]
    np.subtract(a[:, 1:], a[:, :-1], out=q[:, 1:])
    return q


# --------------------------------------------------------------------------------------
# The tools
# --------------------------------------------------------------------------------------


def jointload_chain(jl, p: ChainParams):
    links = [
        jl.Link(f"l{i + 1}", length=float(p.length[i]), mass=float(p.mass[i]),
                com=(float(p.com_x[i]), float(p.com_y[i])), inertia=float(p.inertia[i]))
        for i in range(p.n)
    ]
    return jl.Chain(links=links, gravity=GRAVITY)


def pinocchio_model(pin, p: ChainParams):
    """Revolute-Z chain: joint k at (l_(k-1), 0, 0) in joint k-1's frame."""
    model = pin.Model()
    model.gravity = pin.Motion(np.array([GRAVITY[0], GRAVITY[1], 0.0]), np.zeros(3))
    parent = 0
    for i in range(p.n):
        offset = np.array([p.length[i - 1] if i > 0 else 0.0, 0.0, 0.0])
        placement = pin.SE3(np.eye(3), offset)
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i + 1}")
        inertia = pin.Inertia(float(p.mass[i]), np.array([p.com_x[i], p.com_y[i], 0.0]),
                              np.diag([p.inertia[i]] * 3))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
    return model


def mujoco_xml(p: ChainParams) -> str:
    """Planar chain in the x-y plane, hinges about z, gravity along -y, nothing else."""
    lines = [
        '<mujoco model="planar_chain">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option gravity="{GRAVITY[0]} {GRAVITY[1]} 0">',
        '    <flag contact="disable" constraint="disable" equality="disable" limit="disable"'
        ' frictionloss="disable" spring="disable" damper="disable" actuation="disable" sensor="disable"/>',
        '  </option>',
        '  <default><joint type="hinge" axis="0 0 1" damping="0" armature="0" stiffness="0"'
        ' frictionloss="0" limited="false"/></default>',
        '  <worldbody>',
    ]
    indent = "    "
    def num(v) -> str:  # shortest round-trip decimal of a float64
        return repr(float(v))

    for i in range(p.n):
        x = p.length[i - 1] if i > 0 else 0.0
        ic = num(p.inertia[i])
        lines.append(f'{indent}<body name="b{i + 1}" pos="{num(x)} 0 0">')
        lines.append(f'{indent}  <joint name="j{i + 1}"/>')
        # diaginertia a, b must satisfy the triangle inequality with I_C: use a = b = I_C.
        lines.append(f'{indent}  <inertial pos="{num(p.com_x[i])} {num(p.com_y[i])} 0" '
                     f'mass="{num(p.mass[i])}" diaginertia="{ic} {ic} {ic}"/>')
        indent += "  "
    for i in range(p.n):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


def numpy_inverse_dynamics(p: ChainParams, theta, theta_dot, theta_ddot, g=GRAVITY):
    """The O(n) sums of NOTES.md ("Cost"), vectorised over samples with numpy.

    Fixed base, no muscles or contacts.  Inputs C-ordered (N, n) absolute angles; returns
    (joint_torque (N, n), joint_force (N, n, 2)) as views of (n, N) / (n, 2, N) work arrays.

    Forward over links: u_i = (cos θ_i, sin θ_i), r_i = x_i u_i + y_i w_i,
    a_Ci = a_Ji + θ̈_i k×r_i − θ̇_i² r_i, a_J(i+1) = a_Ji + l_i (θ̈_i w_i − θ̇_i² u_i),
    D_i = m_i a_Ci − m_i g.  Backward: S_k = Σ_{i≥k} D_i, Φ_(k−1,k) = −S_k,
    τ_k = τ_(k+1) + I_Ci θ̈_k + r_k × D_k + l_k u_k × S_(k+1).
    """
    n = p.n
    big_n = theta.shape[0]
    # Per-link rows must be contiguous for numpy to be fast: transpose once. (Copies: th
    # and wd are overwritten below, and for n = 1 the transpose is already contiguous.)
    th = theta.T.copy(order="C")
    wd = theta_dot.T.copy(order="C")
    wdd = np.ascontiguousarray(theta_ddot.T)
    c = np.cos(th)
    s = np.sin(th, out=th)  # th is not needed any more
    w2 = np.multiply(wd, wd, out=wd)
    dx = np.empty((n, big_n))
    dy = np.empty((n, big_n))
    tau = np.empty((n, big_n))
    force = np.empty((n, 2, big_n))
    ajx = np.zeros(big_n)
    ajy = np.zeros(big_n)
    rx = np.empty(big_n)
    ry = np.empty(big_n)
    t1 = np.empty(big_n)
    gx, gy = g
    for i in range(n):
        ci, si, ai, vi = c[i], s[i], wdd[i], w2[i]
        x, y, m, l = p.com_x[i], p.com_y[i], p.mass[i], p.length[i]
        # r = x u + y w, w = (-s, c)
        np.multiply(ci, x, out=rx)
        rx -= y * si
        np.multiply(si, x, out=ry)
        ry += y * ci
        # a_C = a_J + θ̈ (-ry, rx) - θ̇² (rx, ry);  D = m (a_C - g)
        dxi, dyi = dx[i], dy[i]
        np.multiply(ai, ry, out=dxi)
        np.subtract(ajx, dxi, out=dxi)
        np.multiply(vi, rx, out=t1)
        dxi -= t1
        dxi -= gx
        dxi *= m
        np.multiply(ai, rx, out=dyi)
        dyi += ajy
        np.multiply(vi, ry, out=t1)
        dyi -= t1
        dyi -= gy
        dyi *= m
        # local moment: I θ̈ + r × D
        ti = tau[i]
        np.multiply(ai, p.inertia[i], out=ti)
        np.multiply(rx, dyi, out=t1)
        ti += t1
        np.multiply(ry, dxi, out=t1)
        ti -= t1
        if i + 1 < n:
            # a_J(i+1) = a_J + l (θ̈ (-s, c) - θ̇² (c, s))
            np.multiply(ai, si, out=t1)
            t1 += vi * ci
            t1 *= l
            ajx -= t1
            np.multiply(ai, ci, out=t1)
            t1 -= vi * si
            t1 *= l
            ajy += t1
    sx = np.zeros(big_n)
    sy = np.zeros(big_n)
    for k in range(n - 1, -1, -1):
        tk = tau[k]
        if k + 1 < n:
            # + l_k u_k × S_(k+1) + τ_(k+1)
            np.multiply(c[k], sy, out=t1)
            t1 -= s[k] * sx
            t1 *= p.length[k]
            tk += t1
            tk += tau[k + 1]
        sx += dx[k]
        sy += dy[k]
        np.negative(sx, out=force[k, 0])
        np.negative(sy, out=force[k, 1])
    return tau.T, force.transpose(2, 0, 1)


# --------------------------------------------------------------------------------------
# Machine, versions, pinning
# --------------------------------------------------------------------------------------


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cache_sizes() -> str:
    base = Path("/sys/devices/system/cpu/cpu0/cache")
    out = []
    for idx in sorted(base.glob("index*")):
        try:
            level = (idx / "level").read_text().strip()
            kind = (idx / "type").read_text().strip()
            size = (idx / "size").read_text().strip()
        except OSError:
            continue
        tag = {"Data": "d", "Instruction": "i", "Unified": ""}.get(kind, kind)
        out.append(f"L{level}{tag} {size}")
    return ", ".join(out)


def mem_total_gib() -> float:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal"):
                    return int(line.split()[1]) / 2**20
    except OSError:
        pass
    return float("nan")


def simd_flags() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    return " ".join(x for x in ("sse4_2", "avx", "avx2", "fma", "avx512f") if x in flags)
    except OSError:
        pass
    return "?"


def cpu_busy(seconds: float = 1.0) -> float:
    """Fraction of all CPUs busy (any process, including this one) over `seconds`."""
    def read():
        with open("/proc/stat") as f:
            v = [int(t) for t in f.readline().split()[1:]]
        return v[3] + v[4], sum(v)  # idle + iowait, total
    try:
        i0, t0 = read()
        time.sleep(seconds)
        i1, t1 = read()
        return 1.0 - (i1 - i0) / max(1, t1 - t0)
    except (OSError, ValueError, IndexError):
        return float("nan")


class OtherLoad:
    """Share of all CPUs used by *other* processes between start() and stop() (/proc/stat)."""

    def __init__(self):
        try:
            self.tck = os.sysconf("SC_CLK_TCK")
        except (ValueError, OSError, AttributeError):
            self.tck = 100

    def _read(self):
        with open("/proc/stat") as f:
            v = [int(t) for t in f.readline().split()[1:]]
        t = os.times()
        return sum(v) - v[3] - v[4], sum(v), (t.user + t.system) * self.tck

    def start(self) -> None:
        try:
            self.s0 = self._read()
        except (OSError, ValueError, IndexError):
            self.s0 = None

    def stop(self) -> float:
        if self.s0 is None:
            return float("nan")
        b1, t1, o1 = self._read()
        b0, t0, o0 = self.s0
        return max(0.0, ((b1 - b0) - (o1 - o0)) / max(1, t1 - t0))


def git_head() -> str:
    try:
        return subprocess.run(["git", "-C", str(HERE.parent), "describe", "--always", "--dirty"],
                              capture_output=True, text=True, timeout=10).stdout.strip() or "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


class Affinity:
    """Pin the calling thread for single-thread timings (like `taskset -c CPU`)."""

    def __init__(self, cpu: int | None):
        self.ok = hasattr(os, "sched_setaffinity") and cpu is not None
        self.full = os.sched_getaffinity(0) if self.ok else None
        self.cpu = cpu
        if self.ok and cpu not in self.full:
            die(f"--cpu {cpu} is not in this process's affinity mask {sorted(self.full)}")

    def single(self) -> None:
        if self.ok:
            os.sched_setaffinity(0, {self.cpu})

    def all(self) -> None:
        if self.ok:
            os.sched_setaffinity(0, self.full)


# --------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------


@dataclass
class Timer:
    name: str
    fn: Callable[[], object]
    samples: int
    repeats: int
    threads: int = 1
    best_ns: float = math.inf
    times: list = field(default_factory=list)

    @property
    def ns_per_sample(self) -> float:
        return self.best_ns / self.samples


def run_timers(timers: list[Timer], aff: Affinity) -> None:
    """Best of repeats; rounds interleave the tools. The result is freed outside the clock."""
    rounds = max(t.repeats for t in timers)
    for r in range(rounds):
        for t in timers:
            if r >= t.repeats:
                continue
            if t.threads == 1:
                aff.single()
            else:
                aff.all()
            gc.collect()
            t0 = time.perf_counter_ns()
            keep = t.fn()
            t1 = time.perf_counter_ns()
            del keep
            t.times.append(t1 - t0)
            t.best_ns = min(t.best_ns, t1 - t0)
    aff.all()


def per_call_us(fn: Callable[[], object], calls: int) -> tuple[float, float]:
    """(min, median) µs per call over batches of calls."""
    per = []
    batch = max(1, calls // 20)
    for _ in range(20):
        t0 = time.perf_counter_ns()
        for _ in range(batch):
            fn()
        per.append((time.perf_counter_ns() - t0) / batch / 1e3)
    per.sort()
    return per[0], per[len(per) // 2]


# --------------------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------------------


def build_rust() -> Path | None:
    """Build examples/profile_totals in release mode; None (with a note) without cargo."""
    cargo = shutil.which("cargo")
    if cargo is None:
        print("NOTE: no cargo on PATH: the Rust kernel is not timed")
        return None
    print("building the Rust kernel (cargo build --release --example profile_totals) ...")
    sys.stdout.flush()
    r = subprocess.run([cargo, "build", "--release", "--example", "profile_totals"], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        die("cargo build --release --example profile_totals failed:\n" + r.stdout[-3000:])
    meta = subprocess.run([cargo, "metadata", "--format-version", "1", "--no-deps"], cwd=ROOT,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if meta.returncode != 0:
        die("cargo metadata failed:\n" + meta.stdout[-3000:])
    exe = Path(json.loads(meta.stdout)["target_directory"]) / "release" / "examples" / "profile_totals"
    if not exe.exists():
        die(f"built the Rust kernel but found no {exe}")
    return exe


def run_rust(exe: Path, n: int, big_n: int, repeats: int, threads: int) -> float:
    """Best ns/sample of the Rust kernel over `repeats` (it inherits this thread's affinity)."""
    r = subprocess.run([str(exe), str(n), str(big_n), str(repeats), str(threads)], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        die(f"{exe.name} {n} {big_n} failed:\n" + r.stdout[-3000:])
    m = re.search(r"best ([0-9.]+) ns/sample", r.stdout)
    if m is None:
        die(f"unexpected output from {exe.name}: {r.stdout!r}")
    return float(m.group(1))


def parse_args() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=None,
                    help=f"numbers of links (default {' '.join(map(str, DEFAULT_NS))})")
    ap.add_argument("--samples", type=int, default=None, help="samples N (default 10^6; --quick 10^4)")
    ap.add_argument("--quick", action="store_true", help="N = 10^4 and n in {3, 12}: a smoke run")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the fast tools (best of); slow ones use min(3, this)")
    ap.add_argument("--check", type=int, default=256, help="samples of the agreement check")
    ap.add_argument("--rtol", type=float, default=1e-9, help="agreement tolerance, relative to the largest value")
    ap.add_argument("--loop-samples", type=int, default=20000, help="samples of the Python-loop tools (pin.rnea, mj_inverse)")
    ap.add_argument("--max-gb", type=float, default=16.0, help="cap on the arrays of one n (inputs + jointload outputs), GB")
    ap.add_argument("--seed", type=int, default=20210726)
    ap.add_argument("--cpu", type=int, default=0, help="CPU to pin single-thread timings to (default 0)")
    ap.add_argument("--no-pin", action="store_true", help="do not pin single-thread timings")
    ap.add_argument("--skip", nargs="*", default=[], choices=["pinocchio", "mujoco", "numpy", "jointload"],
                    help="tools to leave out")
    ap.add_argument("--jointload-build", default=None, metavar="TEXT",
                    help="what the installed jointload was built from (e.g. a commit), recorded in the report")
    ap.add_argument("--no-rust", action="store_true", help="do not build and time the Rust kernel (examples/profile_totals)")
    ap.add_argument("--plot", action="store_true", help="write benches/out/scaling.png (needs matplotlib)")
    ap.add_argument("--out", type=Path, default=HERE / "out", help="output directory (default benches/out)")
    ap.add_argument("--dynamics-only", action="store_true",
                    help="run only the mass-matrix and forward-dynamics section")
    ap.add_argument("--no-dynamics", action="store_true", help="leave out the mass-matrix and forward-dynamics section")
    ap.add_argument("--static-optimization-only", action="store_true",
                    help="only static optimisation: jointload (1 and 2 threads) against quadprog one sample at a time")
    ap.add_argument("--so-samples", type=int, default=100_000, help="samples of the static-optimisation timing")
    ap.add_argument("--so-loop-samples", type=int, default=2000, help="samples solved one by one with quadprog")
    ap.add_argument("--dyn-n", type=int, nargs="+", default=None,
                    help=f"numbers of links of the dynamics section (default {' '.join(map(str, DYN_NS))}; "
                         f"--quick {' '.join(map(str, QUICK_DYN_NS))})")
    args = ap.parse_args()
    if args.samples is None:
        args.samples = 10_000 if args.quick else 1_000_000
    if args.n is None:
        args.n = list(QUICK_NS if args.quick else DEFAULT_NS)
    if args.dyn_n is None:
        args.dyn_n = list(QUICK_DYN_NS if args.quick else DYN_NS)
    if min(args.n) < 1 or min(args.dyn_n) < 1 or args.samples < 1:
        ap.error("--n, --dyn-n and --samples must be positive")
    if args.dynamics_only and args.no_dynamics:
        ap.error("--dynamics-only and --no-dynamics exclude each other")
    return args


def fmt_ns(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    if x >= 1e4:
        return f"{x:,.0f}"
    if x >= 100:
        return f"{x:.0f}"
    if x >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def fmt_ratio(a: float | None, b: float | None) -> str:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return "—"
    r = a / b
    return f"{r:.0f}×" if r >= 100 else f"{r:.1f}×" if r >= 10 else f"{r:.2f}×"


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    scale = float(np.max(np.abs(b)))
    return float(np.max(np.abs(a - b))) / (scale if scale > 0 else 1.0)


# --------------------------------------------------------------------------------------
# Mass matrix and forward dynamics
# --------------------------------------------------------------------------------------


def lower_ones(n: int) -> np.ndarray:
    """T with theta = T q: absolute angles are the cumulative sums of the relative ones."""
    return np.tril(np.ones((n, n)))


def torques_in_place(chain, x: np.ndarray, chunk: int = 1 << 16) -> None:
    """Replace x[2] (the seeded theta_ddot) by jointload's joint torques at those accelerations.

    In chunks, on all cores (set-up, not timed): forward dynamics of these torques must give
    back the seeded accelerations.
    """
    kw: dict = {"outputs": ("joint_torque",)}
    for start in range(0, x.shape[1], chunk):
        sl = slice(start, start + chunk)
        try:
            r = chain.inverse_dynamics(x[0, sl], x[1, sl], x[2, sl], **kw)
        except TypeError:  # a jointload without outputs=
            kw = {}
            r = chain.inverse_dynamics(x[0, sl], x[1, sl], x[2, sl])
        x[2, sl] = r.joint_torque
        del r


def dynamics_section(args, jl, pin, aff: Affinity, machine: list[str], notes: list[str], cmdline: str) -> None:
    """Mass matrix and forward dynamics against Pinocchio's aba / abaInParallel."""
    have_aba = pin is not None and hasattr(pin, "abaInParallel") and hasattr(pin, "ModelPool")
    dnotes = list(notes)
    if pin is not None and not have_aba:
        dnotes.append("This Pinocchio has no abaInParallel/ModelPool (built without OpenMP?): "
                      "only pin.aba in a Python loop is reported.")
    # The machine lines of the inverse-dynamics run, without those about that run alone.
    machine = [m for m in machine if not m.startswith(("Load after the run", "jointload timed with",
                                                         "jointload has no outputs=", "Rust kernel:"))]
    print("\n# Mass matrix and forward dynamics —", cmdline)
    sys.stdout.flush()
    rows = []
    overheads = {}
    for n in args.dyn_n:
        t_start = time.perf_counter()
        p = make_chain(n, args.seed)
        chain = jointload_chain(jl, p)
        # bytes per sample alive at once: theta, theta_dot, tau (3n), Pinocchio's relative q and
        # v (2n) and its preallocated output (n), a fresh forward-dynamics result (n) and as much
        # again for scratch; the mass matrix adds its n^2 on its own (possibly fewer) samples.
        per_sample = 8 * (3 * n + 2 * n + n + 2 * n)
        big_n = int(min(args.samples, args.max_gb * 1e9 // per_sample))
        big_n = max(big_n, min(args.samples, 1000))
        n_mass = int(min(big_n, max(1000, args.max_gb * 1e9 // (per_sample + 8 * n * n))))
        n_pinb = int(min(big_n, max(50_000, 12_000_000 // n)))
        n_loop = int(min(big_n, args.loop_samples))
        print(f"\n## dynamics, n = {n}: N = {big_n:,} (mass matrix {n_mass:,}, pin batched {n_pinb:,}, "
              f"loops {n_loop:,})")
        sys.stdout.flush()

        x = make_states(n, big_n, args.seed)
        sub = slice(0, min(args.check, big_n))
        seeded = x[2, sub].copy()
        torques_in_place(chain, x)
        theta, theta_dot, tau = x[0], x[1], x[2]  # each C-ordered (N, n)

        # ---------------- agreement first ----------------
        checks = []
        fd = np.asarray(chain.forward_dynamics(theta[sub], theta_dot[sub], joint_torque=tau[sub], threads=1).theta_ddot)
        fd2 = chain.forward_dynamics(theta[sub], theta_dot[sub], joint_torque=tau[sub], threads=2).theta_ddot
        if not np.array_equal(fd, fd2):
            die(f"n={n}: jointload forward_dynamics threads=2 differs from threads=1")
        e = rel_err(fd, seeded)
        checks.append(f"round trip θ̈ {e:.1e}")
        if e > args.rtol:
            die(f"n={n}: forward_dynamics(joint_torque=inverse_dynamics(θ̈).joint_torque) differs from θ̈ by {e:.2e} "
                f"(relative; tolerance {args.rtol:g})")
        mm = np.asarray(chain.mass_matrix(theta[sub], threads=1))
        mm_rel = np.asarray(chain.mass_matrix(theta[sub], coordinates="relative", threads=1))
        if not np.array_equal(mm, chain.mass_matrix(theta[sub], threads=2)):
            die(f"n={n}: jointload mass_matrix threads=2 differs from threads=1")
        t_mat = lower_ones(n)
        e = rel_err(t_mat.T @ mm @ t_mat, mm_rel)
        checks.append(f"M_q vs TᵀMT {e:.1e}")
        if e > args.rtol:
            die(f"n={n}: mass_matrix(coordinates='relative') differs from T^T M T by {e:.2e}")
        q_all = v_all = None
        pool = None
        if pin is not None:
            m_rel = max(n_loop, n_pinb if have_aba else 0, sub.stop)
            q_all, v_all = to_relative(theta[:m_rel]), to_relative(theta_dot[:m_rel])
            model = pinocchio_model(pin, p)
            data = model.createData()
            ddq_pin = np.empty((sub.stop, n))
            m_pin = np.empty((sub.stop, n, n))
            for s in range(sub.stop):
                # Pinocchio's joint torques are jointload's tau_k (moment about J_k on links k..n).
                ddq_pin[s] = pin.aba(model, data, q_all[s], v_all[s], tau[s])
                c = np.array(pin.crba(model, data, q_all[s]))
                m_pin[s] = np.triu(c) + np.triu(c, 1).T  # crba is only bound to fill the upper triangle
            e1, e2 = rel_err(fd, np.cumsum(ddq_pin, axis=1)), rel_err(mm_rel, m_pin)
            checks.append(f"pin.aba θ̈ {e1:.1e}, pin.crba M_q {e2:.1e}")
            if e1 > args.rtol or e2 > args.rtol:
                die(f"n={n}: jointload and Pinocchio disagree: forward dynamics {e1:.2e}, mass matrix {e2:.2e} "
                    f"(relative; tolerance {args.rtol:g}). First sample: jointload {fd[0]}, "
                    f"Pinocchio {np.cumsum(ddq_pin[0])}")
            if have_aba:
                pool = pin.ModelPool(model, 1)
                a_b = np.empty((sub.stop, n)).T  # (n × N) column-major, like q_all[:m].T
                pin.abaInParallel(1, pool, q_all[:sub.stop].T, v_all[:sub.stop].T, tau[:sub.stop].T, a_b)
                e3 = rel_err(a_b.T, ddq_pin)
                checks.append(f"abaInParallel vs aba {e3:.1e}")
                if e3 > 1e-9:  # a wrong layout gives O(1); rounding grows with n
                    die(f"n={n}: abaInParallel (in-place output) differs from aba by {e3:.2e}: "
                        "the output matrix was probably not written in place")
        print(f"agreement on {sub.stop} samples (max |Δ| / max |ref|): " + "; ".join(checks))
        del fd, fd2, mm, mm_rel

        # ---------------- timers ----------------
        timers: list[Timer] = []
        fast, slow = args.repeats, min(3, args.repeats)

        def jl_fd(th=theta, td=theta_dot, tq=tau):
            r = chain.forward_dynamics(th, td, joint_torque=tq, threads=1)
            return r, r.theta_ddot

        timers.append(Timer("jl fd 1t", jl_fd, big_n, fast, 1))
        th_m = theta[:n_mass]
        timers.append(Timer("jl M 1t", lambda th=th_m: chain.mass_matrix(th, threads=1), n_mass, fast, 1))
        if pin is not None:
            if have_aba:
                qb, vb, tb = q_all[:n_pinb].T, v_all[:n_pinb].T, tau[:n_pinb].T
                a_out = np.empty((n_pinb, n)).T
                a_out[...] = 0.0  # touched before the first timing
                timers.append(Timer("pin aba batched 1t",
                                    lambda: pin.abaInParallel(1, pool, qb, vb, tb, a_out), n_pinb, slow, 1))
            ql, vl, tl = q_all[:n_loop], v_all[:n_loop], tau[:n_loop]
            out_a = np.empty((n_loop, n))
            out_m = np.empty((n_loop, n, n))

            def pin_aba_loop():
                aba = pin.aba
                for s in range(n_loop):
                    out_a[s] = aba(model, data, ql[s], vl[s], tl[s])

            def pin_crba_loop():
                crba = pin.crba
                for s in range(n_loop):
                    out_m[s] = crba(model, data, ql[s])

            timers.append(Timer("pin aba loop", pin_aba_loop, n_loop, slow, 1))
            timers.append(Timer("pin crba loop", pin_crba_loop, n_loop, slow, 1))

        checksum = float(x.sum())
        others = OtherLoad()
        others.start()
        run_timers(timers, aff)
        other_load = others.stop()
        if other_load > 0.05:
            print(f"WARNING: other processes used {other_load:.0%} of the CPUs during the timings of n = {n}")
        if float(x.sum()) != checksum:
            die(f"n={n}: a tool modified its input arrays during the dynamics timings")
        res = {t.name: t.ns_per_sample for t in timers}
        counts = {t.name: t.samples for t in timers}
        res["jl M + fd 1t"] = res["jl fd 1t"] + res["jl M 1t"]

        # per-call cost of one sample (batch shape ())
        one = (theta[0].copy(), theta_dot[0].copy(), tau[0].copy())
        aff.single()
        oh = {
            "jl fd ()": per_call_us(lambda: chain.forward_dynamics(one[0], one[1], joint_torque=one[2], threads=1), 20000),
            "jl M ()": per_call_us(lambda: chain.mass_matrix(one[0], threads=1), 20000),
        }
        if pin is not None:
            q0, v0 = q_all[0].copy(), v_all[0].copy()
            oh["pin.aba"] = per_call_us(lambda: pin.aba(model, data, q0, v0, one[2]), 20000)
            oh["pin.crba"] = per_call_us(lambda: pin.crba(model, data, q0), 20000)
        aff.all()
        overheads[n] = oh

        rows.append({"n": n, "N": big_n, "res": res, "counts": counts, "others": other_load})
        print("ns/sample: " + ", ".join(f"{k} {fmt_ns(v)}" for k, v in res.items()))
        print("per call (µs, min/median): " + ", ".join(f"{k} {a:.2f}/{b:.2f}" for k, (a, b) in oh.items()))
        print(f"(n = {n} took {time.perf_counter() - t_start:.0f} s)")
        sys.stdout.flush()
        del x, theta, theta_dot, tau, timers, q_all, v_all, th_m
        pool = None
        gc.collect()

    # ---------------- report ----------------
    machine.append(f"Load after the dynamics run: {cpu_busy():.0%} of all CPUs busy (over 1 s)")
    pin_col = "pin aba batched 1t"
    cols = ["jl fd 1t", "jl M 1t", "jl M + fd 1t", pin_col, "pin aba loop", "pin crba loop"]
    cols = [c for c in cols if any(c in r["res"] for r in rows)]
    header = ["n", "N"] + cols + ["pin aba batched / jl fd", "pin aba batched / jl M", "pin aba batched / (jl M + fd)",
                                  "pin crba loop / jl M", "jl fd ns/link", "others' load"]
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" for _ in header) + "|"]
    for r in rows:
        g = r["res"].get
        cells = [str(r["n"]), f"{r['N']:,}"] + [fmt_ns(g(c)) for c in cols] + [
            fmt_ratio(g(pin_col), g("jl fd 1t")),
            fmt_ratio(g(pin_col), g("jl M 1t")),
            fmt_ratio(g(pin_col), g("jl M + fd 1t")),
            fmt_ratio(g("pin crba loop"), g("jl M 1t")),
            fmt_ns(g("jl fd 1t") / r["n"]),
            f"{r['others']:.0%}",
        ]
        out.append("| " + " | ".join(cells) + " |")
    table = "\n".join(out)
    timed = [c for c in cols if c != "jl M + fd 1t"]
    counts = ["| n | " + " | ".join(timed) + " |", "|" + "|".join("---:" for _ in range(len(timed) + 1)) + "|"]
    for r in rows:
        counts.append(f"| {r['n']} | " + " | ".join(f"{r['counts'].get(c, 0):,}" for c in timed) + " |")
    oh_keys = list(dict.fromkeys(k for o in overheads.values() for k in o))
    oh_rows = ["| n | " + " | ".join(oh_keys) + " |", "|" + "|".join("---:" for _ in range(len(oh_keys) + 1)) + "|"]
    for n, o in overheads.items():
        oh_rows.append(f"| {n} | " + " | ".join(f"{o[k][0]:.2f}" if k in o else "—" for k in oh_keys) + " |")

    verdict = []
    by_n = {r["n"]: r["res"] for r in rows}

    def ratio(a, b):
        return a / b if a is not None and b is not None and b > 0 else None

    in_target = [n for n in by_n if n in DYN_TARGET_NS]
    if not in_target or pin_col not in cols:
        verdict.append("- ≥ 10× faster than Pinocchio abaInParallel (1 thread) for n = 3..12: not assessed "
                       "(no n in 3..12 in this run, or no abaInParallel)")
    else:
        for what, col in (("mass_matrix + forward_dynamics, both per sample (jl M + fd)", "jl M + fd 1t"),
                          ("forward_dynamics alone", "jl fd 1t"), ("mass_matrix alone", "jl M 1t")):
            xs = [(n, ratio(by_n[n].get(pin_col), by_n[n].get(col))) for n in in_target]
            xs = [(n, v) for n, v in xs if v is not None]
            ok = bool(xs) and all(v >= 10 for _, v in xs)
            verdict.append(f"- ≥ 10× faster than Pinocchio abaInParallel (1 thread) for n = 3..12, {what}: "
                           f"{'MET' if ok else 'NOT MET'} — " + ", ".join(f"{v:.1f}× (n={n})" for n, v in xs))
    ns_ = sorted(by_n)
    if len(ns_) >= 2:
        for what, col in (("forward_dynamics", "jl fd 1t"), ("mass_matrix", "jl M 1t")):
            slope = float(np.polyfit(np.log(ns_), np.log([by_n[n][col] for n in ns_]), 1)[0])
            tail = [n for n in ns_ if n >= 6]
            fits = f"{slope:.2f} over n = {ns_[0]}..{ns_[-1]}"
            if len(tail) >= 2 and len(tail) < len(ns_):
                slope_big = float(np.polyfit(np.log(tail), np.log([by_n[n][col] for n in tail]), 1)[0])
                fits += f", {slope_big:.2f} over n ≥ 6"
            fits += "; ns per link: " + ", ".join(f"{by_n[n][col] / n:.1f} (n={n})" for n in ns_)
            if what == "forward_dynamics":
                state = "MET (≤ 2)" if slope <= 2 else "MET (≤ 3)" if slope <= 3 else "NOT MET"
                verdict.append(f"- log-log slope of forward_dynamics time vs n (expected ≤ 2–3; criterion ≤ 3): "
                               f"{state} — {fits}")
            else:
                verdict.append(f"- log-log slope of mass_matrix time vs n (informative; the output is n² per sample): "
                               f"{fits}")
    else:
        verdict.append("- log-log slope vs n: a single n in this run: not assessed")

    text = [
        "# jointload mass matrix and forward dynamics vs Pinocchio\n",
        f"Command: `{cmdline}`\n",
        *[f"- {m}" for m in machine],
        *[f"- NOTE: {m}" for m in dnotes],
        "",
        "ns per sample, best of repeats, float64, one thread, C-ordered (N, n) inputs (absolute angles for "
        "jointload, relative for Pinocchio); tau = jointload's inverse dynamics of seeded accelerations. "
        "jl fd 1t: `chain.forward_dynamics(theta, theta_dot, joint_torque=tau, threads=1)`, returning a fresh "
        "(N, n) theta_ddot; jl M 1t: `chain.mass_matrix(theta, threads=1)`, a fresh (N, n, n) result; "
        "jl M + fd 1t: the sum of the two; pin aba batched 1t: `pin.abaInParallel(1, pool, q, v, tau, a)` into a "
        "preallocated a (no allocation, no page faults: the comparison favours Pinocchio); pin aba / crba loop: "
        "per sample from Python (informative). others' load: share of all CPUs used by other processes during "
        "that n's timings (should be ~0 %).",
        "",
        table,
        "",
        "Samples used per tool:",
        "",
        "\n".join(counts),
        "",
        "Per-call cost of one sample, µs (min over batches; batch shape ()):",
        "",
        "\n".join(oh_rows),
        "",
        "Targets (new algorithms):",
        "",
        *verdict,
        "",
    ]
    report = "\n".join(text)
    print("\n" + report)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "dynamics.md").write_text(report)
    print(f"wrote {args.out / 'dynamics.md'}")

    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            import matplotlib.ticker
        except ImportError:
            print("matplotlib not installed: no dynamics plot")
            return
        fig, ax = plt.subplots(figsize=(7, 5))
        for c in cols:
            pts = [(r["n"], r["res"][c]) for r in rows if c in r["res"]]
            if pts:
                ax.plot(*zip(*pts), marker="o", label=c, linestyle=":" if "loop" in c else "-")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("links n")
        ax.set_ylabel("ns per sample")
        ax.set_xticks([r["n"] for r in rows])
        ax.set_xticklabels([str(r["n"]) for r in rows])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"Mass matrix and forward dynamics of a planar n-link chain\n{cpu_model()}, "
                     f"N up to {max(r['N'] for r in rows):,}", fontsize=10)
        ax.legend(fontsize=8, loc="upper left")
        fig.tight_layout()
        fig.savefig(args.out / "dynamics.png", dpi=120)
        print(f"wrote {args.out / 'dynamics.png'}")


# --------------------------------------------------------------------------------------
# Static optimisation
# --------------------------------------------------------------------------------------


def so_chain(jl, joints: int):
    """A chain of `joints` links with three muscles per joint (an anterior and a posterior one
    spanning it alone, and one spanning it and the next): 3 x 9 for joints = 3, 9 x 27 for 9."""
    links = [jl.Link(f"l{i + 1}", 0.4, 4.0 - 0.3 * i, (0.18, 0.01), 0.05) for i in range(joints)]
    muscles = []
    for k in range(1, joints + 1):
        muscles.append(jl.Muscle(f"a{k}", (k - 1, (0.25 if k > 1 else 0.0, 0.04)), (k, (0.06, 0.035)), max_force=3000.0))
        muscles.append(jl.Muscle(f"p{k}", (k - 1, (0.2 if k > 1 else 0.0, -0.05)), (k, (0.05, -0.03)), max_force=2500.0))
        d = min(k + 1, joints)
        if d == k:
            muscles.append(jl.Muscle(f"b{k}", (k - 2 if k > 1 else 0, (0.3, 0.03)), (k, (0.04, 0.03)), max_force=1500.0))
        else:
            muscles.append(jl.Muscle(f"b{k}", (k - 1, (0.15 if k > 1 else 0.0, -0.04)), (d, (0.05, -0.025)), max_force=1500.0))
    return jl.Chain(links=links, muscles=muscles, gravity=(0.0, -9.81))


def so_trajectory(joints: int, samples: int):
    """A smooth motion: every link swings about hanging down, 1 s per cycle, over 10 s."""
    t = np.linspace(0.0, 10.0, samples)[:, None]
    phase = np.arange(joints)[None, :] * 0.7
    w = 2.0 * np.pi
    amp = 0.25
    theta = -np.pi / 2 + amp * np.sin(w * t + phase)
    return theta, amp * w * np.cos(w * t + phase), -amp * w * w * np.sin(w * t + phase)


def first_touch_cost(mb: int = 64) -> tuple[float, float]:
    """ms per MB to write memory fresh from the system (np.empty, first write: page faults and
    the system zeroing the pages), and to write it again: what a call returning new arrays
    pays for its outputs on top of computing them."""
    n = mb * (1 << 20) // 8
    keep = []  # held, so that each array is fresh memory, not the last one's
    fresh = again = float("inf")
    for _ in range(3):
        a = np.empty(n)
        keep.append(a)
        t0 = time.perf_counter()
        a.fill(1.0)
        t1 = time.perf_counter()
        a.fill(2.0)
        t2 = time.perf_counter()
        fresh, again = min(fresh, t1 - t0), min(again, t2 - t1)
    return fresh * 1e3 / mb, again * 1e3 / mb


def stream_scaling(mb: int = 32, passes: int = 5) -> tuple[float, float]:
    """(GB/s of one thread, two threads / one) for a pure memory stream: each thread reads a
    third as much as it writes (about what static optimisation's 3 x 9 call moves per sample)
    over arrays larger than the last-level cache, in numpy (which runs without the GIL).
    What a kernel that moves memory can gain from a second thread on this machine."""
    import threading

    n = mb * (1 << 20) // 8
    src = [np.ones(n // 3) for _ in range(2)]
    dst = [np.empty(n) for _ in range(2)]
    for d in dst:
        d.fill(0.0)  # first-touched here, not in the timing

    def sweep(i: int) -> None:
        for _ in range(passes):
            for part in range(3):
                np.multiply(src[i], 1.0001, out=dst[i][part * (n // 3):(part + 1) * (n // 3)])

    def timed(threads: int) -> float:
        ts = [threading.Thread(target=sweep, args=(i,)) for i in range(threads)]
        t0 = time.perf_counter()
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        return time.perf_counter() - t0

    one = two = float("inf")
    for _ in range(5):
        one, two = min(one, timed(1)), min(two, timed(2))
    gbs = passes * (n + n // 3) * 8 / one / 1e9
    return gbs, 2 * one / two


_COMPUTE_PROBE = r"""
import hashlib, os, threading, time
import numpy as np

def scaling(work, reps):
    def timed(threads):
        ts = [threading.Thread(target=work, args=(reps,)) for _ in range(threads)]
        t0 = time.perf_counter()
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        return (time.perf_counter() - t0) / threads
    one = two = float("inf")
    for _ in range(7):
        one, two = min(one, timed(1)), min(two, timed(2))
    return one / reps, one / two

k = 160
def product(reps):
    a, b, c = np.random.rand(k, k), np.random.rand(k, k), np.empty((k, k))
    for _ in range(reps):
        np.dot(a, b, out=c)
data = os.urandom(1 << 16)
def digest(reps):
    for _ in range(reps):
        hashlib.sha256(data).digest()
t, fma = scaling(product, 200)
_, chain = scaling(digest, 200)
print(2 * k**3 / t / 1e9, fma, chain)
"""


def compute_scaling() -> tuple[float, float, float] | None:
    """(GFLOP/s of one thread, two threads / one) for a float64 kernel bound by the throughput
    of the multiply-add units (a 160 x 160 matrix product, in L2, one BLAS thread per Python
    thread), and two threads / one for a kernel bound by the latency of one dependent chain
    (SHA-256 of 64 KB).  Both run without the GIL, in a child process whose BLAS is held to
    one thread.  Two logical CPUs that share one core's arithmetic units give the first far
    less than 2 and the second nearly 2; a kernel gets what its mix of the two allows."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-c", _COMPUTE_PROBE], env=env, stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        return None
    gflops, fma, chain = (float(x) for x in r.stdout.split())
    return gflops, fma, chain


def static_optimization_section(args, jl, aff: Affinity) -> None:
    import quadprog  # type: ignore[import-untyped]

    fresh, again = first_touch_cost()
    print("\n## Static optimisation (p = 2), ns per sample\n")
    print(f"Writing memory fresh from the system costs {fresh:.2f} ms per MB here, writing it again "
          f"{again:.2f} ms per MB. A call returning new arrays pays that for its outputs "
          "(216 bytes per sample on 3 × 9, 600 on 9 × 27); with out= it writes arrays reused from "
          "the call before.\n")
    gbs, scaling = stream_scaling()
    print(f"A memory stream (write 3 bytes for each byte read, 43 MB per pass) runs at {gbs:.1f} GB/s on one "
          f"thread here, and two threads move {scaling:.2f}× as much per second: the ceiling of "
          "two threads for a kernel bound by memory.\n")
    compute = compute_scaling()
    if compute is not None:
        gflops, fma, chain = compute
        print(f"Arithmetic: a float64 matrix product bound by the multiply-add units (160 × 160, one BLAS "
              f"thread each) runs at {gflops:.1f} GFLOP/s on one thread, and two threads do {fma:.2f}× as "
              f"much; a kernel bound by the latency of one dependent chain (SHA-256) gets {chain:.2f}× "
              "from two. The two figures bound what a kernel of mixed arithmetic can gain here.\n")
    print("| chain | outputs | jointload, 1 thread | jointload, 2 threads | 2 threads / 1 | quadprog, one by one | quadprog / jointload | iterations (mean) | optimal |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for joints in (3, 9):
        chain = so_chain(jl, joints)
        th, thd, thdd = so_trajectory(joints, args.so_samples)
        reserves = 200.0  # reserves keep every sample feasible
        m, n = chain.n_muscles, chain.n_links
        shapes = {"muscle_forces": (m,), "activation": (m,), "reserve_torque": (n,), "joint_torque": (n,), "objective": ()}
        bufs = {k: np.empty((args.so_samples,) + v) for k, v in shapes.items()}
        # One thread (pinned) and two, alternately, so that a slow spell of the machine falls
        # on both; new arrays, then the same calls writing into out= arrays.
        best: dict[tuple[str, int], float] = {}
        for mode in ("new", "out="):
            times: dict[int, list[float]] = {1: [], 2: []}
            for _ in range(args.repeats):
                for threads in (1, 2):
                    (aff.single if threads == 1 else aff.all)()
                    extra = {"out": bufs} if mode == "out=" else {}
                    t0 = time.perf_counter()
                    so = chain.static_optimization(th, thd, thdd, reserves=reserves, threads=threads, **extra)
                    times[threads].append(time.perf_counter() - t0)
            for t, v in times.items():
                best[mode, t] = min(v) / args.so_samples * 1e9
        aff.all()
        so = chain.static_optimization(th, thd, thdd, reserves=reserves)
        # quadprog on the first samples, one QP per sample, with jointload's R and tau (not timed).
        k = min(args.so_loop_samples, args.so_samples)
        arms = chain.moment_arms(th[:k])
        tau = so.joint_torque[:k]
        fmax = np.array([mu.max_force for mu in chain.muscles])
        g = np.diag(np.concatenate([2.0 / fmax**2, np.full(n, 2.0 / reserves**2)]))
        box = np.vstack([np.eye(m + n)[:m], -np.eye(m + n)[:m]])
        a0 = np.zeros(m + n)
        aff.single()
        t0 = time.perf_counter()
        xs = []
        for i in range(k):
            c = np.vstack([np.hstack([arms[i], np.eye(n)]), box]).T
            b = np.concatenate([tau[i], np.zeros(m), -fmax])
            xs.append(quadprog.solve_qp(g, a0, c, b, meq=n)[0])
        qp = (time.perf_counter() - t0) / k * 1e9
        aff.all()
        err = float(np.max(np.abs(np.array(xs)[:, :m] - so.muscle_forces[:k])))
        ok = float(np.mean(so.status == "optimal"))
        for mode in ("new", "out="):
            one, two = best[mode, 1], best[mode, 2]
            label = "new arrays" if mode == "new" else "out= arrays, reused"
            print(f"| {joints} joints × {3 * joints} muscles | {label} | {fmt_ns(one)} | {fmt_ns(two)} | {one / two:.2f}× "
                  f"| {fmt_ns(qp)} | {qp / one:.0f}× | {so.iterations.mean():.2f} | {ok:.0%} |")
        print(f"  (N = {args.so_samples}; quadprog on the first {k} samples; largest force difference {err:.2e} N)")
        sys.stdout.flush()


def main() -> None:
    args = parse_args()
    cmdline = "python " + " ".join([os.path.relpath(__file__, Path.cwd())] + sys.argv[1:])

    # ---- imports: jointload is required, the peers are optional (reported as missing) ----
    skip = set(args.skip)
    try:
        import jointload as jl
    except ImportError as e:
        die(f"cannot import jointload ({e}); from the repository root run `pip install .`")
    pin = mujoco = None
    notes: list[str] = []
    if "pinocchio" not in skip:
        try:
            import pinocchio as pin
        except ImportError as e:
            notes.append(f"Pinocchio not installed ({e}): left out.")
    if "mujoco" not in skip:
        try:
            import mujoco
        except ImportError as e:
            notes.append(f"MuJoCo not installed ({e}): left out.")
    have_batched = pin is not None and hasattr(pin, "rneaInParallel") and hasattr(pin, "ModelPool")
    if pin is not None and not have_batched:
        notes.append("This Pinocchio has no rneaInParallel/ModelPool (built without OpenMP?): "
                     "only pin.rnea in a Python loop is reported.")
    use_numpy = "numpy" not in skip

    aff = Affinity(None if args.no_pin else args.cpu)
    n_cpus = os.cpu_count()
    mask = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    machine = [
        f"CPU: {cpu_model()} ({n_cpus} logical CPUs, affinity {mask}; {simd_flags()}; {cache_sizes()})",
        f"Memory: {mem_total_gib():.1f} GiB; {platform.system()} {platform.release()}",
        f"Python {platform.python_version()}, numpy {np.__version__}, jointload {jl.__version__} "
        f"({'built from ' + args.jointload_build if args.jointload_build else 'repository at git ' + git_head()}, "
        f"{Path(jl.__file__).parent})"
        + (f", Pinocchio {pin.__version__}" if pin is not None else "")
        + (f", MuJoCo {mujoco.__version__}" if mujoco is not None else ""),
        f"Pinning: {'single-thread timings on CPU %d (sched_setaffinity, as taskset -c %d)' % (args.cpu, args.cpu) if aff.ok else 'none'}; "
        f"best of {args.repeats} (slow tools: best of {min(3, args.repeats)}), rounds interleaved",
    ]
    busy = cpu_busy()
    machine.append(f"Load before the run: {busy:.0%} of all CPUs busy (over 1 s)")
    print("# jointload vs peers —", cmdline)
    for m in machine:
        print(m)
    if busy > 0.1:
        print(f"WARNING: the machine is {busy:.0%} busy before the run: timings will be disturbed")
    for m in notes:
        print("NOTE:", m)
    sys.stdout.flush()

    if args.static_optimization_only:
        static_optimization_section(args, jl, aff)
        return
    have_dynamics = hasattr(jl.Chain, "forward_dynamics") and hasattr(jl.Chain, "mass_matrix")
    if args.dynamics_only:
        if not have_dynamics:
            die("this jointload has no Chain.forward_dynamics / Chain.mass_matrix: nothing to time")
        dynamics_section(args, jl, pin, aff, machine, notes, cmdline)
        return

    # jointload's 2-thread pool is created on first use and its workers inherit the caller's
    # affinity then: create it now, unpinned.
    warm = jointload_chain(jl, make_chain(2, args.seed))
    z = np.zeros((64, 2))
    warm.inverse_dynamics(z, z, z, threads=2)
    warm.inverse_dynamics(z, z, z, threads=1)
    # Totals only (the targets' kind of call) through `outputs=` where this jointload has it; older builds
    # always return every output.
    global TOTALS
    try:
        warm.inverse_dynamics(z, z, z, threads=1, outputs=("joint_torque", "joint_force"))
        TOTALS = {"outputs": ("joint_torque", "joint_force")}
        machine.append("jointload timed with outputs=(\"joint_torque\", \"joint_force\") (totals only)")
    except TypeError:
        TOTALS = {}
        machine.append("jointload has no outputs= argument: timed with every output computed")
    print(machine[-1])
    global OUT_OK
    try:
        warm.inverse_dynamics(z, z, z, threads=1, outputs=("joint_torque",), out={"joint_torque": np.empty((64, 2))})
        OUT_OK = True
    except TypeError:
        OUT_OK = False
    rust = None if args.no_rust or "jointload" in args.skip else build_rust()
    if rust is not None:
        machine.append(f"Rust kernel: {os.path.relpath(rust, ROOT)} (cargo build --release --example profile_totals)")

    rows = []
    overheads = {}
    for n in args.n:
        p = make_chain(n, args.seed)
        # bytes per sample: 3n inputs + jointload's outputs (it returns all 8 output arrays,
        # 11n + 2 doubles, and keeps a copy of theta: n doubles) + the floor's copy (3n) + the
        # out= buffers (3n).
        per_sample_bytes = 8 * (3 * n + 12 * n + 2 + 3 * n + 3 * n)  # (the Rust run comes after, alone)
        big_n = int(min(args.samples, args.max_gb * 1e9 // per_sample_bytes))
        big_n = max(big_n, min(args.samples, 1000))
        # slower peers: fewer samples at large n, still far beyond cache for the batched ones
        n_numpy = int(min(big_n, max(100_000, 24_000_000 // n)))
        n_pinb = int(min(big_n, max(50_000, 12_000_000 // n)))
        n_loop = int(min(big_n, args.loop_samples))
        print(f"\n## n = {n}: N = {big_n:,} (numpy {n_numpy:,}, pin batched {n_pinb:,}, loops {n_loop:,})")
        sys.stdout.flush()

        t0 = time.perf_counter()
        x = make_states(n, big_n, args.seed)
        theta, theta_dot, theta_ddot = x[0], x[1], x[2]
        chain = jointload_chain(jl, p)
        sub = slice(0, min(args.check, big_n))

        # ---------------- agreement first ----------------
        ref = chain.inverse_dynamics(theta[sub], theta_dot[sub], theta_ddot[sub], threads=1)
        tau_jl, phi_jl = np.asarray(ref.joint_torque), np.asarray(ref.joint_force)
        checks = []
        ref2 = chain.inverse_dynamics(theta[sub], theta_dot[sub], theta_ddot[sub], threads=2)
        if not (np.array_equal(ref2.joint_torque, tau_jl) and np.array_equal(ref2.joint_force, phi_jl)):
            die(f"n={n}: jointload threads=2 differs from threads=1")
        if TOTALS:
            ref3 = chain.inverse_dynamics(theta[sub], theta_dot[sub], theta_ddot[sub], threads=1, **TOTALS)
            if not (np.array_equal(ref3.joint_torque, tau_jl) and np.array_equal(ref3.joint_force, phi_jl)):
                die(f"n={n}: jointload with {TOTALS} differs from the default call")
            del ref3
        if use_numpy:
            tau_np, phi_np = numpy_inverse_dynamics(p, theta[sub], theta_dot[sub], theta_ddot[sub])
            e1, e2 = rel_err(tau_np, tau_jl), rel_err(phi_np, phi_jl)
            checks.append(f"numpy τ {e1:.1e}, Φ {e2:.1e}")
            if e1 > args.rtol or e2 > args.rtol:
                die(f"n={n}: numpy implementation and jointload disagree: torque {e1:.2e}, force {e2:.2e} "
                    f"(relative to the largest value; tolerance {args.rtol:g})")
        q_all = v_all = a_all = None
        if pin is not None or mujoco is not None:
            m_rel = max(n_loop, n_pinb if have_batched else 0, sub.stop)
            q_all, v_all, a_all = (to_relative(x[j, :m_rel]) for j in range(3))
        if pin is not None:
            model = pinocchio_model(pin, p)
            data = model.createData()
            tau_pin = np.empty_like(tau_jl)
            phi_pin = np.empty_like(phi_jl)
            for s in range(sub.stop):
                tau_pin[s] = pin.rnea(model, data, q_all[s], v_all[s], a_all[s])
                pin.forwardKinematics(model, data, q_all[s])  # rnea leaves data.oMi stale
                for k in range(n):
                    # data.f[k+1]: force of link k-1 on the subtree k.. (local frame); Φ = -that
                    phi_pin[s, k] = -(data.oMi[k + 1].rotation @ data.f[k + 1].linear)[:2]
            e1, e2 = rel_err(tau_jl, tau_pin), rel_err(phi_jl, phi_pin)
            checks.append(f"pin.rnea τ {e1:.1e}, Φ {e2:.1e}")
            if e1 > args.rtol or e2 > args.rtol:
                die(f"n={n}: jointload and Pinocchio rnea disagree: torque {e1:.2e}, joint force {e2:.2e} "
                    f"(relative; tolerance {args.rtol:g}). First sample: jointload {tau_jl[0]}, Pinocchio {tau_pin[0]}")
            if have_batched:
                pool = pin.ModelPool(model, 1)
                m_chk = sub.stop
                tau_b = np.empty((m_chk, n)).T  # (n × N) column-major, like q_all[:m].T
                pin.rneaInParallel(1, pool, q_all[:m_chk].T, v_all[:m_chk].T, a_all[:m_chk].T, tau_b)
                e3 = rel_err(tau_b.T, tau_pin)
                checks.append(f"rneaInParallel vs rnea {e3:.1e}")
                if e3 > 1e-12:
                    die(f"n={n}: rneaInParallel (in-place output) differs from rnea by {e3:.2e}: "
                        "the output matrix was probably not written in place")
        if mujoco is not None:
            mj_model = mujoco.MjModel.from_xml_string(mujoco_xml(p))
            mj_data = mujoco.MjData(mj_model)
            if mj_model.nv != n:
                die(f"n={n}: MuJoCo model has nv={mj_model.nv}")
            tau_mj = np.empty_like(tau_jl)
            for s in range(sub.stop):
                mj_data.qpos[:] = q_all[s]
                mj_data.qvel[:] = v_all[s]
                mj_data.qacc[:] = a_all[s]
                mujoco.mj_inverse(mj_model, mj_data)
                tau_mj[s] = mj_data.qfrc_inverse
            e1 = rel_err(tau_jl, tau_mj)
            checks.append(f"mj_inverse τ {e1:.1e}")
            if e1 > args.rtol:
                die(f"n={n}: jointload and MuJoCo mj_inverse disagree: torque {e1:.2e} (relative; tolerance "
                    f"{args.rtol:g}). First sample: jointload {tau_jl[0]}, MuJoCo {tau_mj[0]}")
        print(f"agreement on {sub.stop} samples (max |Δ| / max |ref|): " + "; ".join(checks))
        del ref, ref2

        # ---------------- timers ----------------
        timers: list[Timer] = []
        fast, slow = args.repeats, min(3, args.repeats)
        bufs = None

        def jl_call(threads: int, totals: bool = True, th=theta, td=theta_dot, tdd=theta_ddot):
            kw = TOTALS if totals else {}

            def f():
                r = chain.inverse_dynamics(th, td, tdd, threads=threads, **kw)
                return r, r.joint_torque, r.joint_force
            return f

        timers.append(Timer("jointload 1t", jl_call(1), big_n, fast, 1))
        timers.append(Timer("jointload 2t", jl_call(2), big_n, fast, 2))
        if TOTALS and OUT_OK:
            # ones, not zeros: calloc'd zeros would leave the first touch to the first timing
            bufs = {"joint_torque": np.ones((big_n, n)), "joint_force": np.ones((big_n, n, 2))}

            def jl_out(threads: int, th=theta, td=theta_dot, tdd=theta_ddot, b=bufs):
                def f():
                    r = chain.inverse_dynamics(th, td, tdd, threads=threads, out=b, **TOTALS)
                    return r, r.joint_torque, r.joint_force
                return f
            timers.append(Timer("jl 1t out=", jl_out(1), big_n, fast, 1))
            timers.append(Timer("jl 2t out=", jl_out(2), big_n, fast, 2))
        if TOTALS:
            # informative: the default call, which returns every inverse-dynamics output
            timers.append(Timer("jl 1t all outputs", jl_call(1, totals=False), big_n, slow, 1))
        floor_out = np.empty_like(x)
        np.copyto(floor_out, x)  # touch every page once
        timers.append(Timer("floor", lambda out=floor_out, src=x: np.copyto(out, src), big_n, fast, 1))
        timers.append(Timer("floor+alloc", lambda src=x: src.copy(), big_n, fast, 1))
        if use_numpy:
            xs = x[:, :n_numpy]
            timers.append(Timer("numpy", lambda: numpy_inverse_dynamics(p, xs[0], xs[1], xs[2]), n_numpy, slow, 1))
        if pin is not None:
            if have_batched:
                qb, vb, ab = q_all[:n_pinb].T, v_all[:n_pinb].T, a_all[:n_pinb].T
                tau_out = np.empty((n_pinb, n)).T
                tau_out[...] = 0.0
                timers.append(Timer("pin batched 1t", lambda: pin.rneaInParallel(1, pool, qb, vb, ab, tau_out),
                                    n_pinb, slow, 1))
            ql, vl, al = q_all[:n_loop], v_all[:n_loop], a_all[:n_loop]
            out_l = np.empty((n_loop, n))

            def pin_loop():
                rnea = pin.rnea
                for s in range(n_loop):
                    out_l[s] = rnea(model, data, ql[s], vl[s], al[s])
            timers.append(Timer("pin rnea loop", pin_loop, n_loop, slow, 1))
        if mujoco is not None:
            ql, vl, al = q_all[:n_loop], v_all[:n_loop], a_all[:n_loop]
            out_m = np.empty((n_loop, n))

            def mj_loop():
                inv = mujoco.mj_inverse
                d = mj_data
                qpos, qvel, qacc, qfrc = d.qpos, d.qvel, d.qacc, d.qfrc_inverse
                for s in range(n_loop):
                    qpos[:] = ql[s]
                    qvel[:] = vl[s]
                    qacc[:] = al[s]
                    inv(mj_model, d)
                    out_m[s] = qfrc
            timers.append(Timer("mujoco loop", mj_loop, n_loop, slow, 1))

        checksum = float(x.sum())
        others = OtherLoad()
        others.start()
        run_timers(timers, aff)
        other_load = others.stop()
        if other_load > 0.05:
            print(f"WARNING: other processes used {other_load:.0%} of the CPUs during the timings of n = {n}")
        if float(x.sum()) != checksum:
            die(f"n={n}: a tool modified its input arrays during the timings")
        res = {t.name: t.ns_per_sample for t in timers}
        counts = {t.name: t.samples for t in timers}
        if rust is not None:
            # After the Python timings, with this process's arrays still held (as in the run).
            for threads in (1, 2):
                (aff.single if threads == 1 else aff.all)()
                res[f"rust {threads}t"] = run_rust(rust, n, big_n, args.repeats, threads)
                counts[f"rust {threads}t"] = big_n
            aff.all()
            print(f"rust kernel: 1t {res['rust 1t']:.1f}, 2t {res['rust 2t']:.1f} ns/sample")

        # the big outputs must also agree (numpy vs jointload over the whole numpy batch)
        if use_numpy:
            r = chain.inverse_dynamics(xs[0], xs[1], xs[2], threads=2)
            tn, fn_ = numpy_inverse_dynamics(p, xs[0], xs[1], xs[2])
            e1, e2 = rel_err(tn, r.joint_torque), rel_err(fn_, r.joint_force)
            if e1 > args.rtol or e2 > args.rtol:
                die(f"n={n}: numpy and jointload disagree on the timed batch: {e1:.2e}, {e2:.2e}")
            del r, tn, fn_

        # per-call overhead: one sample (batch shape ()) and (1, n)
        one = (theta[0].copy(), theta_dot[0].copy(), theta_ddot[0].copy())
        aff.single()
        oh = {}
        oh["jl ()"] = per_call_us(lambda: chain.inverse_dynamics(*one, threads=1), 20000)
        if TOTALS:
            oh["jl () totals"] = per_call_us(lambda: chain.inverse_dynamics(*one, threads=1, **TOTALS), 20000)
        one2 = tuple(a[None, :] for a in one)
        oh["jl (1,n)"] = per_call_us(lambda: chain.inverse_dynamics(*one2, threads=1), 20000)
        oh["jl (1,n) t=None"] = per_call_us(lambda: chain.inverse_dynamics(*one2), 5000)
        if pin is not None:
            q0, v0, a0 = q_all[0].copy(), v_all[0].copy(), a_all[0].copy()
            oh["pin.rnea"] = per_call_us(lambda: pin.rnea(model, data, q0, v0, a0), 20000)
        if mujoco is not None:
            oh["mj_inverse"] = per_call_us(lambda: mujoco.mj_inverse(mj_model, mj_data), 20000)
        aff.all()
        overheads[n] = oh

        rows.append({"n": n, "N": big_n, "res": res, "counts": counts, "others": other_load})
        line = ", ".join(f"{k} {fmt_ns(v)}" for k, v in res.items())
        print(f"ns/sample: {line}")
        print("per call (µs, min/median): " + ", ".join(f"{k} {a:.2f}/{b:.2f}" for k, (a, b) in oh.items()))
        print(f"(n = {n} took {time.perf_counter() - t0:.0f} s)")
        sys.stdout.flush()
        del x, theta, theta_dot, theta_ddot, floor_out, timers, q_all, v_all, a_all
        bufs = None
        gc.collect()

    # ---------------- report ----------------
    busy_after = cpu_busy()
    machine.append(f"Load after the run: {busy_after:.0%} of all CPUs busy (over 1 s)")
    cols = ["jointload 1t", "jointload 2t", "jl 1t out=", "jl 2t out=", "rust 1t", "rust 2t", "jl 1t all outputs",
            "pin batched 1t", "pin rnea loop", "mujoco loop", "numpy", "floor", "floor+alloc"]
    cols = [c for c in cols if any(c in r["res"] for r in rows)]
    header = ["n", "N"] + [f"{c}" for c in cols] + [
        "pin batched / jl 1t", "pin batched / jl 1t out=", "numpy / jl 1t", "jl 1t / floor", "jl 1t / jl 2t",
        "jl 1t out= / jl 2t out=", "jl 1t / rust 1t", "jl 1t out= / rust 1t", "others' load"]
    out = []
    out.append("| " + " | ".join(header) + " |")
    out.append("|" + "|".join("---:" for _ in header) + "|")
    for r in rows:
        g = r["res"].get
        cells = [str(r["n"]), f"{r['N']:,}"] + [fmt_ns(g(c)) for c in cols] + [
            fmt_ratio(g("pin batched 1t"), g("jointload 1t")),
            fmt_ratio(g("pin batched 1t"), g("jl 1t out=")),
            fmt_ratio(g("numpy"), g("jointload 1t")),
            fmt_ratio(g("jointload 1t"), g("floor")),
            fmt_ratio(g("jointload 1t"), g("jointload 2t")),
            fmt_ratio(g("jl 1t out="), g("jl 2t out=")),
            fmt_ratio(g("jointload 1t"), g("rust 1t")),
            fmt_ratio(g("jl 1t out="), g("rust 1t")),
            f"{r['others']:.0%}",
        ]
        out.append("| " + " | ".join(cells) + " |")
    table = "\n".join(out)

    counts = ["| n | " + " | ".join(cols) + " |", "|" + "|".join("---:" for _ in range(len(cols) + 1)) + "|"]
    for r in rows:
        counts.append(f"| {r['n']} | " + " | ".join(f"{r['counts'].get(c, 0):,}" for c in cols) + " |")
    counts_table = "\n".join(counts)

    oh_keys = list(dict.fromkeys(k for o in overheads.values() for k in o))
    oh_rows = ["| n | " + " | ".join(oh_keys) + " |", "|" + "|".join("---:" for _ in range(len(oh_keys) + 1)) + "|"]
    for n, o in overheads.items():
        oh_rows.append(f"| {n} | " + " | ".join(f"{o[k][0]:.2f}" if k in o else "—" for k in oh_keys) + " |")
    oh_table = "\n".join(oh_rows)

    # ---------------- verdicts on the targets ----------------
    verdict = []
    by_n = {r["n"]: r["res"] for r in rows}

    def ratio(a, b):
        return a / b if a is not None and b is not None and b > 0 else None

    # Each target is assessed for both calls: into preallocated arrays (out=, like Pinocchio's
    # rneaInParallel into tau and like the Rust bench) and returning a fresh result.
    calls = [("out=", "jl 1t out=", "jl 2t out="), ("fresh result", "jointload 1t", "jointload 2t")]
    calls = [c for c in calls if any(c[1] in v for v in by_n.values())]

    def assess(title: str, values, ok, fmt) -> None:
        parts = []
        for label, xs in values:
            xs = [(n, x) for n, x in xs if x is not None]
            if xs:
                verdict_ = "MET" if all(ok(x) for _, x in xs) else "NOT MET"
                parts.append(f"{label}: {verdict_} — " + ", ".join(f"{fmt(x)} (n={n})" for n, x in xs))
        if parts:
            verdict.append(f"- {title}: " + "; ".join(parts))

    assess("Within 2× of the memory floor (1 thread; jl / floor)",
           [(lab, [(n, ratio(v.get(c1), v.get("floor"))) for n, v in by_n.items()]) for lab, c1, _ in calls],
           lambda x: x <= 2, lambda x: f"{x:.2f}×")
    for n0, target in ((3, 20), (48, 10)):
        v = by_n.get(n0)
        if v and "pin batched 1t" in v:
            assess(f"≥ {target}× faster than Pinocchio rneaInParallel (1 thread) at n = {n0}",
                   [(lab, [(n0, ratio(v["pin batched 1t"], v.get(c1)))]) for lab, c1, _ in calls],
                   lambda x, t=target: x >= t, lambda x: f"{x:.1f}×")
    assess("≥ 20× faster than numpy",
           [(lab, [(n, ratio(v.get("numpy"), v.get(c1))) for n, v in by_n.items()]) for lab, c1, _ in calls],
           lambda x: x >= 20, lambda x: f"{x:.1f}×")
    ns_ = sorted(by_n)
    if len(ns_) >= 3:
        t = np.array([by_n[n]["jointload 1t"] for n in ns_])
        per_link = t / np.array(ns_)
        slope = np.polyfit(np.log(ns_), np.log(t), 1)[0]
        big = [n for n in ns_ if n >= 6]
        slope_big = np.polyfit(np.log(big), np.log([by_n[n]["jointload 1t"] for n in big]), 1)[0] if len(big) >= 2 else float("nan")
        spread = per_link[[i for i, n in enumerate(ns_) if n >= 6]] if len(big) else per_link
        lin = 0.8 <= slope_big <= 1.2 and spread.max() / spread.min() <= 1.5
        verdict.append(f"- O(n) per sample (log-log slope of jl 1t vs n; ~1 = linear, criterion slope in [0.8, 1.2] "
                       f"and ns/link within 1.5× for n ≥ 6): {'MET' if lin else 'NOT MET'} — slope {slope:.2f} over "
                       f"n = {ns_[0]}..{ns_[-1]}, {slope_big:.2f} over n ≥ 6; ns per link: "
                       + ", ".join(f"{x:.1f} (n={n})" for n, x in zip(ns_, per_link)))
    if all(r["N"] >= 100_000 for r in rows):
        assess("2 threads ≥ 1.8× one thread for N ≥ 10^5",
               [(lab, [(n, ratio(v.get(c1), v.get(c2))) for n, v in by_n.items()]) for lab, c1, c2 in calls],
               lambda x: x >= 1.8, lambda x: f"{x:.2f}×")
    else:
        verdict.append("- 2 threads ≥ 1.8× one thread for N ≥ 10^5: N < 10^5 in this run: not assessed")
    pr = [(n, ratio(v.get("jointload 1t"), v.get("rust 1t")), ratio(v.get("jl 1t out="), v.get("rust 1t")))
          for n, v in by_n.items()]
    pr = [t for t in pr if t[1] is not None]
    if pr:
        # (the memory cap may trim N at large n by a percent or two)
        big_enough = all(r["N"] >= 950_000 for r in rows)
        worst_out = max((t[2] for t in pr if t[2] is not None), default=None)
        met = worst_out is not None and worst_out <= 1.10
        if worst_out is None:
            big_enough = False  # no out= in this jointload: nothing like-for-like to assess
        verdict.append(
            "- Python within 10 % of the Rust kernel at N = 10^6 (1 thread; the Rust run writes into "
            "preallocated outputs, so the like-for-like Python call is out=): "
            f"{('MET' if met else 'NOT MET') if big_enough else 'N < 10^6 in this run: not assessed'} — out=: "
            + ", ".join(f"{c:.2f}× (n={n})" for n, _, c in pr if c is not None)
            + "; allocating a fresh result: " + ", ".join(f"{b:.2f}× (n={n})" for n, b, _ in pr))
    else:
        verdict.append("- Python within 10 % of the Rust kernel: not measured (--no-rust, or no cargo).")

    text = [
        "# jointload vs peers\n",
        f"Command: `{cmdline}`\n",
        *[f"- {m}" for m in machine],
        *[f"- NOTE: {m}" for m in notes],
        "",
        "ns per sample, best of repeats, float64, C-ordered (N, n) inputs; jointload: totals "
        "(joint_torque and joint_force) through Python, returning a fresh result (jointload 1t/2t) or into "
        "preallocated arrays (jl 1t/2t out=); rust 1t/2t: the Rust kernel alone (examples/profile_totals, "
        "outputs preallocated); jl 1t all outputs: the default call, every output "
        "of inverse dynamics; Pinocchio/MuJoCo: torques only; floor: "
        "copying 3n doubles in and 3n out per sample into a preallocated buffer (floor+alloc: into a fresh array). "
        "others' load: share of all CPUs used by other processes during that n's timings (should be ~0 %).",
        "",
        table,
        "",
        "Samples used per tool:",
        "",
        counts_table,
        "",
        "Per-call cost of one sample, µs (min over batches; jl (): batch shape (), every output; "
        "jl () totals: outputs=(joint_torque, joint_force); jl (1,n): one row; t=None: all cores):",
        "",
        oh_table,
        "",
        "Targets:",
        "",
        *verdict,
        "",
    ]
    report = "\n".join(text)
    print("\n" + report)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "compare.md").write_text(report)
    print(f"wrote {args.out / 'compare.md'}")

    if not args.no_dynamics:
        if have_dynamics:
            dynamics_section(args, jl, pin, aff, machine, notes, cmdline)
        else:
            print("NOTE: this jointload has no Chain.forward_dynamics / Chain.mass_matrix: "
                  "the mass-matrix and forward-dynamics section is left out")

    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            import matplotlib.ticker
        except ImportError:
            print("matplotlib not installed: no plot")
            return
        fig, ax = plt.subplots(figsize=(7, 5))
        for c in cols:
            pts = [(r["n"], r["res"][c]) for r in rows if c in r["res"]]
            if pts:
                ax.plot(*zip(*pts), marker="o", label=c,
                        linestyle="--" if c.startswith("floor") else ":" if c == "jl 1t all outputs" else "-")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("links n")
        ax.set_ylabel("ns per sample")
        ax.set_xticks([r["n"] for r in rows])
        ax.set_xticklabels([str(r["n"]) for r in rows])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"Inverse dynamics of a planar n-link chain\n{cpu_model()}, N up to {max(r['N'] for r in rows):,}",
                     fontsize=10)
        ax.legend(fontsize=8, loc="upper left", ncol=2)
        fig.tight_layout()
        fig.savefig(args.out / "scaling.png", dpi=120)
        print(f"wrote {args.out / 'scaling.png'}")


if __name__ == "__main__":
    main()
