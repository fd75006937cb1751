"""An IMU's position relative to the others, from the data alone (no twin).

Two accelerometers on one rigid body read specific forces that differ only by the relative acceleration
of their positions (gravity is common): ``f_p - f_q = K(t) (r_p - r_q)``, ``K = [alpha x] + [omega x]
[omega x]`` with omega the body rates (every gyro measures them) and alpha their derivative.  With the
other IMUs at their stated positions, an offset ``dr`` of IMU p is linear least squares:

    f_p - f_q - K (r_p0 - r_q0) = K dr     for every other IMU q, every sample,

constant biases removed by centring each trial's columns.  The twin's motions do not enter, so a twin
whose roll is a few per cent off (a different BEM code) does not leak into the lever arm, as it did when
the offset was fitted against the twin's predicted specific force.

Rates and their derivative come from a Savitzky-Golay filter over about a tenth of the dominant period;
the specific-force difference is smoothed by the same filter, so both sides see the same bandwidth.
An axis the motions do not excite (x under a pure roll: alpha x r and the centripetal term have no x part
along x) gives a zero column and is reported unresolved.
"""

from __future__ import annotations

import numpy as np

__all__ = ["relative_position_rows", "skew"]


def skew(v: np.ndarray) -> np.ndarray:
    """(n, 3, 3) cross-product matrices of (n, 3) vectors: skew(v) @ r = v x r."""
    v = np.asarray(v, float)
    z = np.zeros(v.shape[0])
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], -1), np.stack([v[:, 2], z, -v[:, 0]], -1),
                     np.stack([-v[:, 1], v[:, 0], z], -1)], 1)


def _dominant_period(t, w) -> float:
    x = w - w.mean(axis=0)
    k = int(np.argmax(np.sum(x * x, axis=0)))
    y = x[:, k]
    dt = float(np.median(np.diff(t)))
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size))) ** 2
    f = np.fft.rfftfreq(y.size, dt)
    spec[0] = 0.0
    fp = f[int(np.argmax(spec))]
    return 1.0 / fp if fp > 0 else 10.0


def relative_position_rows(trial, point: str, positions: dict, *, max_samples: int = 4000):
    """(A, y) rows of the least squares ``A dr = y`` for the offset of IMU ``point`` in one trial, against
    every other IMU of ``positions`` (name -> stated body position, m) the trial holds; None when the trial
    has no other IMU or too few samples.  Rows are centred per reference (biases) and subsampled to at
    most ``max_samples`` per reference."""
    from scipy.signal import savgol_filter

    if point not in trial.imu:
        return None
    tp, fp, wp = (np.asarray(a, float) for a in trial.imu[point])
    refs = [q for q in sorted(trial.imu) if q != point and q in positions]
    if not refs or tp.size < 64:
        return None
    dt = float(np.median(np.diff(tp)))
    gyros = [wp] + [np.column_stack([np.interp(tp, np.asarray(trial.imu[q][0], float), np.asarray(trial.imu[q][2],
                                                                                                  float)[:, j])
                                     for j in range(3)]) for q in refs]
    w = np.mean(gyros, axis=0)  # every gyro measures the same body rates: their mean has less noise
    if not np.all(np.isfinite(w)):
        return None
    T = _dominant_period(tp, w)
    n = max(7, int(round(0.1 * T / dt)) | 1)
    if n >= tp.size:
        return None
    ws = savgol_filter(w, n, 3, axis=0)
    alpha = savgol_filter(w, n, 3, deriv=1, delta=dt, axis=0)
    K = skew(alpha) + skew(ws) @ skew(ws)
    step = max(1, tp.size // max_samples)
    sl = slice(n, tp.size - n, step)  # the filter's ends are one-sided
    r_p0 = np.asarray(positions[point], float)
    rows_A, rows_y = [], []
    for q in refs:
        tq, fq = np.asarray(trial.imu[q][0], float), np.asarray(trial.imu[q][1], float)
        fqi = np.column_stack([np.interp(tp, tq, fq[:, j]) for j in range(3)])
        d = savgol_filter(fp - fqi, n, 3, axis=0)
        y = d - K @ (r_p0 - np.asarray(positions[q], float))
        A = K[sl]
        y = y[sl]
        A = A - A.mean(axis=0)
        y = y - y.mean(axis=0)
        # axis by axis, each in time order (the residuals' serial correlation is then along time)
        rows_A.append(A.transpose(1, 0, 2).reshape(-1, 3))
        rows_y.append(y.T.reshape(-1))
    A, y = np.vstack(rows_A), np.concatenate(rows_y)
    ok = np.all(np.isfinite(A), axis=1) & np.isfinite(y)
    if ok.sum() < 16:
        return None
    return A[ok], y[ok]

