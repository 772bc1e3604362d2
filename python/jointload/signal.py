"""Filtering and differentiation of recorded motion (needs scipy).

Two differentiations amplify noise: 0.3° of noise on a knee angle sampled at 100 Hz is tens
of rad/s² after two finite differences, and as many N·m of knee torque. Filter first.

* :func:`lowpass` — the zero-lag Butterworth filter of movement science: a Butterworth of
  ``order`` run forward and backward (order 2: the "4th-order zero-lag" filter), its design
  cut-off corrected so that the two passes together are 3 dB down at ``cutoff`` (Winter 2009,
  *Biomechanics and Motor Control of Human Movement*, 4th ed.: for two passes of a 2nd-order
  filter the design frequency is ``cutoff / 0.802``). The correction is applied to
  the pre-warped frequency of the bilinear design, so the −3 dB point is exact at any
  sampling rate: ``tan(pi f_d / fs) = tan(pi cutoff / fs) / C`` with
  ``C = (2**(1/2) - 1)**(1 / (2 order))``.
* :func:`residual_analysis` — Winter's (2009) choice of the cut-off: the residual
  between the signal and its filtered version over a range of cut-offs, a straight line fitted
  to the high-frequency part (where only noise is left), and the cut-off at which the residual
  equals that line's intercept.
* :func:`derivative` — first or second derivatives by central finite differences, by
  Savitzky–Golay, or by a quintic smoothing spline.

Filter the kinematics and the ground reaction with the same cut-off: filtering only one of
them makes spurious joint-moment peaks at heel strike, where the force changes faster than the
filtered motion can.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["derivative", "design_cutoff", "lowpass", "residual_analysis"]


def _scipy_signal():  # type: ignore[no-untyped-def]
    try:
        import scipy.signal as ss  # type: ignore[import-untyped, unused-ignore]
    except ImportError:  # pragma: no cover - scipy is a dependency of the pipeline
        raise ImportError("jointload.signal needs scipy: pip install scipy") from None
    return ss


def design_cutoff(cutoff: float, fs: float, order: int = 2) -> float:
    """The design frequency (Hz) of one pass so that two passes are 3 dB down at ``cutoff``."""
    if not (0.0 < cutoff < fs / 2):
        raise ValueError(f"cutoff: expected a frequency in (0, {fs / 2:g}) Hz (below Nyquist), found {cutoff!r}")
    c = (math.sqrt(2.0) - 1.0) ** (1.0 / (2 * order))
    warped = math.tan(math.pi * cutoff / fs) / c
    return fs / math.pi * math.atan(warped)


def lowpass(
    x: ArrayLike, fs: float, cutoff: float, *, order: int = 2, axis: int = 0
) -> NDArray[np.float64]:
    """Zero-lag Butterworth low-pass of ``x`` sampled at ``fs`` Hz along ``axis``, 3 dB down at
    ``cutoff`` Hz after both passes. Edges are padded by odd extension (scipy's filtfilt
    default), which keeps a trend through the ends."""
    ss = _scipy_signal()
    if not (fs > 0 and math.isfinite(fs)):
        raise ValueError(f"fs: expected a sampling rate > 0 Hz, found {fs!r}")
    if order < 1:
        raise ValueError(f"order: expected an integer >= 1, found {order!r}")
    b, a = ss.butter(order, design_cutoff(cutoff, fs, order), btype="low", fs=fs)
    data = np.asarray(x, dtype=np.float64)
    return np.asarray(ss.filtfilt(b, a, data, axis=axis), dtype=np.float64)


def residual_analysis(
    x: ArrayLike,
    fs: float,
    cutoffs: ArrayLike | None = None,
    *,
    order: int = 2,
    noise_from: float | None = None,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Winter's residual analysis of a 1-D signal: returns (the chosen cut-off, the cut-offs
    tried, their residuals R(f) = rms(x - lowpass(x, f))). The line through the residuals of
    the cut-offs above ``noise_from`` (default: the upper half of those tried) is the noise's;
    the chosen cut-off is where R falls to that line's intercept."""
    data = np.asarray(x, dtype=np.float64)
    if data.ndim != 1:
        raise ValueError(f"x: expected a 1-D signal, found shape {data.shape}")
    tried = np.asarray(cutoffs if cutoffs is not None else np.arange(0.5, min(25.0, 0.4 * fs), 0.5), dtype=np.float64)
    residuals = np.array([math.sqrt(float(np.mean((data - lowpass(data, fs, f, order=order)) ** 2))) for f in tried])
    start = noise_from if noise_from is not None else float(tried[len(tried) // 2])
    high = tried >= start
    if high.sum() < 2:
        raise ValueError("noise_from: expected at least two cut-offs above it")
    slope, intercept = np.polyfit(tried[high], residuals[high], 1)
    below = np.flatnonzero(residuals <= intercept)
    chosen = float(tried[below[0]]) if below.size else float(tried[-1])
    return chosen, tried, residuals


def derivative(
    x: ArrayLike,
    fs: float,
    *,
    order: Literal[1, 2] = 1,
    method: Literal["finite", "savgol", "spline"] = "finite",
    window: int = 11,
    polyorder: int = 4,
    smoothing: float = 0.0,
    axis: int = 0,
) -> NDArray[np.float64]:
    """The first or second time derivative of ``x`` sampled at ``fs`` Hz along ``axis``.

    * ``"finite"``: central differences, second order at the ends too (numpy.gradient, once
      per order). Exact for quadratics.
    * ``"savgol"``: Savitzky–Golay (scipy), ``window`` samples (odd), ``polyorder``; exact for
      polynomials of degree up to ``polyorder``.
    * ``"spline"``: a quintic spline through the samples (``smoothing`` = 0) or smoothing them
      (scipy's UnivariateSpline ``s``, the allowed sum of squared residuals), differentiated.
    """
    if order not in (1, 2):
        raise ValueError(f"order: expected 1 or 2, found {order!r}")
    if not (fs > 0 and math.isfinite(fs)):
        raise ValueError(f"fs: expected a sampling rate > 0 Hz, found {fs!r}")
    data = np.asarray(x, dtype=np.float64)
    dt = 1.0 / fs
    if method == "finite":
        out = data
        for _ in range(order):
            out = np.gradient(out, dt, axis=axis, edge_order=2)
        return np.asarray(out, dtype=np.float64)
    if method == "savgol":
        ss = _scipy_signal()
        if window % 2 == 0 or window <= polyorder:
            raise ValueError(f"window: expected an odd number of samples > polyorder ({polyorder}), found {window}")
        if polyorder < order:
            raise ValueError(f"polyorder: expected at least the derivative's order ({order}), found {polyorder}")
        return np.asarray(ss.savgol_filter(data, window, polyorder, deriv=order, delta=dt, axis=axis), dtype=np.float64)
    if method == "spline":
        from scipy.interpolate import UnivariateSpline  # type: ignore[import-untyped, unused-ignore]

        moved = np.moveaxis(data, axis, 0)
        t = np.arange(moved.shape[0]) * dt
        flat = moved.reshape(moved.shape[0], -1)
        out = np.empty_like(flat)
        for j in range(flat.shape[1]):
            out[:, j] = UnivariateSpline(t, flat[:, j], k=5, s=smoothing).derivative(order)(t)
        return np.moveaxis(out.reshape(moved.shape), 0, axis)
    raise ValueError(f"method: expected 'finite', 'savgol' or 'spline', found {method!r}")
