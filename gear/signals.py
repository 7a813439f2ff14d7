"""Signal analysis of time series: amplitudes, dominant frequencies and the shimmy type.

* Amplitude: half the peak-to-peak range over the analysis window.
* Dominant frequency: the highest peak of the Hann-windowed amplitude spectrum of the signal
  minus its mean, refined by parabolic interpolation of the log-magnitude around the peak bin
  (accurate to a small fraction of the bin width 1/T for a steady periodic signal).
* Shimmy type: the DoF that carries the largest share of the oscillation energy
  E_i = k_i var(q_i) + I_i var(q_i') over the window (the same energy weighting as the modal
  participation of :mod:`reduced_model.linear`); ``'none'`` when the motion has died out
  (psi below 1e-3 deg and both strut-bottom deflections below 1e-3 mm peak-to-peak/2).
"""

from __future__ import annotations

import numpy as np

from gear.dof import dominant_dof, energy_shares

__all__ = ["amplitude", "dominant_frequency", "spectrum", "energy_shares",
           "dominant_dof_of_window", "NONE_THRESHOLD_DEG", "NONE_THRESHOLD_MM"]

NONE_THRESHOLD_DEG = 1e-3
NONE_THRESHOLD_MM = 1e-3


def amplitude(signal: np.ndarray) -> float:
    """Half the peak-to-peak range of ``signal`` (same unit as the signal)."""
    s = np.asarray(signal, dtype=float)
    return 0.5 * float(np.ptp(s)) if s.size else 0.0


def spectrum(t: np.ndarray, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of a uniformly sampled signal (mean removed, Hann window).

    Returns
    -------
    (freq_hz, magnitude)
        Frequencies [Hz] and spectral magnitude (signal units, window-corrected so a pure
        sine of amplitude A shows a peak of about A).
    """
    t = np.asarray(t, dtype=float)
    s = np.asarray(signal, dtype=float)
    if s.size < 4:
        return np.zeros(1), np.zeros(1)
    dt = (t[-1] - t[0]) / (t.size - 1)
    w = np.hanning(s.size)
    mag = np.abs(np.fft.rfft((s - s.mean()) * w)) * 2.0 / w.sum()
    return np.fft.rfftfreq(s.size, dt), mag


def dominant_frequency(t: np.ndarray, signal: np.ndarray) -> float:
    """Frequency [Hz] of the largest spectral peak (0 if the signal is constant)."""
    f, mag = spectrum(t, signal)
    if mag.size < 3 or not np.any(mag[1:] > 0):
        return 0.0
    i = int(np.argmax(mag[1:])) + 1
    if 1 <= i < mag.size - 1 and mag[i - 1] > 0 and mag[i + 1] > 0:
        a, b, c = np.log(mag[i - 1]), np.log(mag[i]), np.log(mag[i + 1])
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        return float(f[i] + shift * (f[1] - f[0]))
    return float(f[i])


def dominant_dof_of_window(psi_amp_deg: float, delta_amp_mm: float, beta_amp_mm: float,
                           shares: dict[str, float]) -> str:
    """The dominant DoF of a window of a run: 'psi', 'delta', 'beta' (largest energy share)
    or 'none' (motion died out)."""
    if (psi_amp_deg < NONE_THRESHOLD_DEG and delta_amp_mm < NONE_THRESHOLD_MM
            and beta_amp_mm < NONE_THRESHOLD_MM):
        return "none"
    return dominant_dof(shares)
