"""Sensor models of the truth: IMUs, pose tracker, wave probes.

Internal states are on the integrator's step; a sensor filters (2nd-order Butterworth at 0.4 of its
sample rate, causal, as an IMU's anti-alias filter), samples at its rate, adds white noise, a constant
bias and quantises.  A sensor may lag (its value at t - lag stamped t).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfilt

G = 9.81


@dataclass(frozen=True)
class SensorSpec:
    noise: float = 0.0
    bias: float = 0.0
    quantum: float = 0.0
    lag_s: float = 0.0


def point_kinematics(x, v, a, r):
    """Specific force (body axes, gravity included) (n, 3) and body rates (n, 3) at body point r (from the
    CoG, m) of a sway-heave-roll motion x, v, a (n, 3)."""
    phi, p, pd = x[:, 2], v[:, 2], a[:, 2]
    c, s = np.cos(phi), np.sin(phi)
    ry = r[1] * c - r[2] * s
    rz = r[1] * s + r[2] * c
    ay = a[:, 0] - pd * rz - p * p * ry
    az = a[:, 1] + pd * ry - p * p * rz + G  # a_P + (0, 0, g): specific force in the earth frame
    f = np.column_stack([np.zeros_like(phi), c * ay + s * az, -s * ay + c * az])
    w = np.column_stack([p, np.zeros_like(p), np.zeros_like(p)])
    return f, w


def point_position(x, r):
    """Earth-frame displacement (n, 3) of body point r from its rest position."""
    phi = x[:, 2]
    c, s = np.cos(phi), np.sin(phi)
    return np.column_stack([np.zeros_like(phi), x[:, 0] + r[1] * c - r[2] * s - r[1],
                            x[:, 1] + r[1] * s + r[2] * c - r[2]])


def sample(t_int, y, fs, spec: SensorSpec, rng, *, t_out=None, filt=True):
    """Filter, delay, sample at fs (or at t_out), add noise, bias, quantise.  y (n,) or (n, k)."""
    y = np.asarray(y, float)
    dt = t_int[1] - t_int[0]
    if filt:
        sos = butter(2, 0.4 * fs, fs=1.0 / dt, output="sos")
        # filter the deviation from the first value (a held start is no step for the filter)
        y0 = y[:1]
        y = sosfilt(sos, y - y0, axis=0) + y0
    if t_out is None:
        t_out = np.arange(t_int[0], t_int[-1] + 1e-9, 1.0 / fs)
    src = t_out - spec.lag_s
    if y.ndim == 1:
        out = np.interp(src, t_int, y)
    else:
        out = np.column_stack([np.interp(src, t_int, y[:, k]) for k in range(y.shape[1])])
    out = out + spec.bias + spec.noise * rng.standard_normal(out.shape)
    if spec.quantum:
        out = np.round(out / spec.quantum) * spec.quantum
    return t_out, out
