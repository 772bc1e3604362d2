"""jl.signal: the two-pass filter's -3 dB point at the requested cut-off (its frequency
response, and a sinusoid filtered end to end), residual analysis choosing a cut-off close to
the best one for a signal of known content and noise, and derivatives of known functions."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("scipy")
import scipy.signal as ss  # noqa: E402

from jointload import signal  # noqa: E402


@pytest.mark.parametrize(("fs", "cutoff", "order"), [(100.0, 6.0, 2), (1000.0, 15.0, 2), (50.0, 20.0, 2), (200.0, 10.0, 4)])
def test_two_passes_are_3_db_down_at_the_cutoff(fs: float, cutoff: float, order: int) -> None:
    b, a = ss.butter(order, signal.design_cutoff(cutoff, fs, order), fs=fs)
    _, h = ss.freqz(b, a, worN=[cutoff], fs=fs)
    assert abs(h[0]) ** 2 == pytest.approx(2 ** -0.5, rel=1e-9)  # both passes: |H|^2
    # Without the correction the two passes would be 6 dB down (the quantity being tested).
    b0, a0 = ss.butter(order, cutoff, fs=fs)
    _, h0 = ss.freqz(b0, a0, worN=[cutoff], fs=fs)
    assert abs(h0[0]) ** 2 == pytest.approx(0.5, rel=1e-9)


def test_a_sinusoid_at_the_cutoff_keeps_1_over_sqrt_2_of_its_amplitude() -> None:
    fs, fc = 100.0, 6.0
    t = np.arange(4000) / fs
    y = signal.lowpass(np.sin(2 * np.pi * fc * t), fs, fc)
    middle = y[1000:3000]
    assert np.sqrt(2 * np.mean(middle**2)) == pytest.approx(2 ** -0.5, rel=2e-3)
    # A slow sinusoid passes unchanged, with no lag (zero phase).
    slow = np.sin(2 * np.pi * 0.5 * t)
    np.testing.assert_allclose(signal.lowpass(slow, fs, fc)[500:3500], slow[500:3500], atol=1e-3)


def test_residual_analysis_chooses_a_cutoff_near_the_best() -> None:
    rng = np.random.default_rng(3)
    fs = 100.0
    t = np.arange(1000) / fs
    truth = np.sin(2 * np.pi * 1.2 * t) + 0.4 * np.sin(2 * np.pi * 3.1 * t + 0.3) + 0.1 * np.sin(2 * np.pi * 4.7 * t)
    noisy = truth + 0.02 * rng.standard_normal(t.size)
    chosen, tried, residuals = signal.residual_analysis(noisy, fs)
    assert residuals.shape == tried.shape and np.all(np.diff(residuals[tried > 6]) <= 1e-3)
    error = {f: math.sqrt(float(np.mean((signal.lowpass(noisy, fs, f) - truth)[100:-100] ** 2))) for f in tried}
    best = min(error.values())
    assert 4.0 <= chosen <= 15.0
    assert error[chosen] <= 2.0 * best, (chosen, error[chosen], best)
    assert error[chosen] < 0.02  # below the noise the raw signal carries


@pytest.mark.parametrize("method", ["finite", "savgol", "spline"])
def test_derivatives_of_known_functions(method: str) -> None:
    fs = 200.0
    t = np.arange(400) / fs
    w = 2 * np.pi * 1.5
    x = np.sin(w * t)
    d1 = signal.derivative(x, fs, order=1, method=method)
    d2 = signal.derivative(x, fs, order=2, method=method)
    inner = slice(20, -20)
    tol1, tol2 = {"finite": (2e-3, 2e-2), "savgol": (1e-4, 1e-2), "spline": (1e-6, 1e-4)}[method]
    np.testing.assert_allclose(d1[inner], w * np.cos(w * t)[inner], atol=tol1 * w)
    np.testing.assert_allclose(d2[inner], -w * w * x[inner], atol=tol2 * w * w)
    # Polynomials: finite differences are exact for quadratics, Savitzky-Golay up to its order.
    p = 3.0 * t**2 - 2.0 * t + 0.5
    if method == "finite":
        np.testing.assert_allclose(signal.derivative(p, fs, method="finite"), 6.0 * t - 2.0, atol=1e-9)
    if method == "savgol":
        q = t**4 - t**3 + p
        np.testing.assert_allclose(signal.derivative(q, fs, method="savgol", polyorder=4), 4 * t**3 - 3 * t**2 + 6 * t - 2, atol=1e-8)
        np.testing.assert_allclose(signal.derivative(q, fs, order=2, method="savgol", polyorder=4), 12 * t**2 - 6 * t + 6, atol=1e-6)


def test_bad_arguments_say_what_was_expected() -> None:
    with pytest.raises(ValueError, match=r"cutoff: expected a frequency in \(0, 50\) Hz"):
        signal.lowpass(np.zeros(50), 100.0, 60.0)
    with pytest.raises(ValueError, match="fs: expected a sampling rate > 0 Hz"):
        signal.derivative(np.zeros(5), 0.0)
    with pytest.raises(ValueError, match="method: expected 'finite', 'savgol' or 'spline'"):
        signal.derivative(np.zeros(5), 10.0, method="magic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="window: expected an odd number"):
        signal.derivative(np.zeros(50), 10.0, method="savgol", window=10)
    with pytest.raises(ValueError, match=r"polyorder: expected at least the derivative's order \(2\)"):
        signal.derivative(np.zeros(50), 10.0, order=2, method="savgol", polyorder=1)
