"""Incident wave fields that drive the time-domain twin: synthesised, regular or measured.

A :class:`WaveField` is a long-crested sea: components ``(omega_i, A_i)`` travelling
in one direction ``heading`` (going-towards, ``docs/conventions.md``), complex
amplitudes ``A_i`` at the hydro-frame origin, so that

    eta(x, y, t) = Re sum_i A_i exp(i (k_i (x cos beta + y sin beta) - omega_i t)).

Three ways to make one:

* :meth:`WaveField.from_spectrum` -- random phases from a seed.  Amplitudes are
  *deterministic* by default, ``a_i = sqrt(2 S(omega_i) d_omega_i)`` (the realised
  spectrum equals the target in every bin, as a basin calibrates), or Rayleigh
  with ``random_amplitudes=True`` (a true Gaussian-process sample).  Frequencies are
  either a uniform FFT grid with ``d_omega = 2 pi / duration`` (``method="fft"``: the
  record does not repeat within the run and forcing costs one FFT; thousands of
  components) or ``n`` bins with a random frequency inside each bin
  (``method="jittered"``: no repeat period at all; few components, which the
  nonlinear Froude-Krylov force needs because its cost grows with their number).
* :meth:`WaveField.regular` -- one component.
* :meth:`WaveField.from_record` -- a *measured* elevation record at a probe
  (position relative to the mean CoG, known heading): its discrete Fourier
  transform gives the components at the probe, which are moved to the origin with
  the dispersion relation, ``A_0 = A_probe exp(-i k (x_p cos beta + y_p sin beta))``.
  The reconstruction is exact at the probe's sample times (within the kept band) and
  periodic with the record length: near the record's ends the field at other points
  wraps around, for about (distance from the probe) / (group velocity) seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from vtwin.base.errors import WaveRecordError
from vtwin.hydro.hydrodb import wavenumber

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a hard dependency of the time-domain paths
    njit = None

ANCHOR_EVERY = 64
"""Uniform times: exact phasors every this many samples, a rotation in between (see harmonic_series)."""
MIN_ROTATED = 16
"""Fewest uniform times for the rotation (below, the direct sum: its exp calls are few anyway)."""


@dataclass(frozen=True)
class WaveField:
    """Long-crested incident wave components (see the module docstring).

    Attributes
    ----------
    omega : (n,) angular frequencies, rad/s, > 0
    amplitude : (n,) complex amplitudes A_i at the hydro-frame origin, m
    heading : direction of travel, rad (going-towards)
    g, water_depth : m/s^2, m (inf for deep water)
    t0 : time origin of the phasors, s (components are A_i exp(-i omega_i (t - t0)))
    uniform : the frequencies are the uniform grid j * d_omega (j integer), so
        time series can be made by FFT
    d_omega : grid spacing when ``uniform``, rad/s
    info : provenance for reports (kind, hs_m, tp_s, seed, ...)
    """

    omega: np.ndarray
    amplitude: np.ndarray
    heading: float
    g: float = 9.81
    water_depth: float = math.inf
    t0: float = 0.0
    uniform: bool = False
    d_omega: float = 0.0
    info: dict = field(default_factory=dict)

    # ------------------------------------------------------------------ basic properties
    @cached_property
    def k(self) -> np.ndarray:
        """Wavenumbers, rad/m (computed once: finite depth solves the dispersion relation)."""
        return wavenumber(self.omega, self.g, self.water_depth)

    @property
    def n(self) -> int:
        return int(self.omega.size)

    @property
    def variance(self) -> float:
        """Variance of the elevation, sum |A_i|^2 / 2, m^2."""
        return float(0.5 * np.sum(np.abs(self.amplitude) ** 2))

    @property
    def hs(self) -> float:
        """Significant wave height 4 sqrt(m0) of the realised components, m."""
        return 4.0 * math.sqrt(self.variance)

    def at_point(self, x: float, y: float) -> np.ndarray:
        """Complex amplitudes of the elevation at a horizontal position (hydro frame), m."""
        b = self.heading
        return self.amplitude * np.exp(1j * self.k * (x * math.cos(b) + y * math.sin(b)))

    def elevation(self, t, x: float = 0.0, y: float = 0.0) -> np.ndarray:
        """Elevation time series at (x, y) (m) for times t (s)."""
        return harmonic_series(self.at_point(x, y)[:, None], self.omega, np.asarray(t, float) - self.t0,
                               uniform=self.uniform, d_omega=self.d_omega)[:, 0]

    def phasors(self, t: float) -> np.ndarray:
        """z_i(t) = A_i exp(-i omega_i (t - t0))."""
        return self.amplitude * np.exp(-1j * self.omega * (t - self.t0))

    def band_limited(self, lo: float, hi: float) -> tuple["WaveField", float]:
        """Components with lo <= omega <= hi, and the share of the variance they keep."""
        keep = (self.omega >= lo) & (self.omega <= hi)
        v = self.variance
        out = WaveField(self.omega[keep], self.amplitude[keep], self.heading, self.g, self.water_depth,
                        self.t0, self.uniform, self.d_omega, dict(self.info))
        return out, (out.variance / v if v > 0 else 1.0)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def regular(cls, amplitude_m: float, period_s: float, heading: float, *, phase: float = 0.0,
                g: float = 9.81, water_depth: float = math.inf) -> "WaveField":
        """A regular wave eta = a cos(omega t - phase) at the origin."""
        if not (amplitude_m >= 0 and period_s > 0):
            raise ValueError("regular wave needs amplitude_m >= 0 and period_s > 0")
        w = 2 * math.pi / period_s
        return cls(np.array([w]), np.array([amplitude_m * np.exp(1j * phase)]), heading, g, water_depth,
                   info={"kind": "regular", "amplitude_m": amplitude_m, "period_s": period_s})

    @classmethod
    def from_spectrum(cls, spectrum, heading: float, *, seed, omega_min: float, omega_max: float,
                      method: str = "jittered", n_components: int = 200, duration_s: float | None = None,
                      random_amplitudes: bool = False, g: float = 9.81, water_depth: float = math.inf,
                      info: dict | None = None) -> "WaveField":
        """Random-phase realisation of a one-sided spectrum S(omega) (m^2 s/rad, a callable).

        Parameters
        ----------
        spectrum : callable omega (rad/s) -> S (m^2 s/rad)
        heading : rad, going-towards
        seed : int; phases (and jitter) are reproducible from it
        omega_min, omega_max : band of the components, rad/s (the database's range)
        method : "jittered" (``n_components`` bins, a uniform random frequency in each) or
            "fft" (uniform grid j * 2 pi / duration_s inside the band; needs ``duration_s``)
        random_amplitudes : Rayleigh amplitudes instead of deterministic ones
        """
        from vtwin.signals.spectra import wave_components

        if not 0 < omega_min < omega_max:
            raise ValueError("need 0 < omega_min < omega_max (rad/s)")
        if method == "fft":
            if not duration_s or duration_s <= 0:
                raise ValueError("method='fft' needs duration_s > 0 (the repeat period)")
            dw = 2 * math.pi / duration_s
            j = np.arange(math.ceil(omega_min / dw), math.floor(omega_max / dw) + 1)
            grid = j * dw
            uniform = True
        elif method == "jittered":
            if n_components < 1:
                raise ValueError("n_components must be >= 1")
            edges = np.linspace(omega_min, omega_max, n_components + 1)
            jitter = np.random.default_rng([int(seed), 7]).uniform(0.0, 1.0, n_components)
            grid = edges[:-1] + jitter * np.diff(edges)
            dw = 0.0
            uniform = False
        else:
            raise ValueError(f"method must be 'jittered' or 'fft', got {method!r}")
        comps = wave_components(spectrum, grid, seed=seed, random_amplitudes=random_amplitudes)
        if method == "jittered":
            # each jittered frequency stands for its own bin (not the midpoint cell wave_components assumes):
            # rescale; a Rayleigh amplitude scales with sqrt(bin width) too, so the same draws are kept
            amp = comps.amplitude * np.sqrt(np.diff(edges) / comps.d_omega)
            A = amp * np.exp(1j * comps.phase)
        else:
            A = comps.complex_amplitude
        meta = {"kind": "irregular", "seed": int(seed), "method": method, "random_amplitudes": random_amplitudes,
                "n_components": int(grid.size)}
        meta.update(info or {})
        return cls(grid, A, heading, g, water_depth, 0.0, uniform, dw, meta)

    @classmethod
    def from_record(cls, t, eta, *, heading: float, probe_xy=(0.0, 0.0), omega_min: float | None = None,
                    omega_max: float | None = None, g: float = 9.81, water_depth: float = math.inf,
                    rtol_dt: float = 1e-3) -> "WaveField":
        """Components that reproduce a measured elevation record at a probe.

        Parameters
        ----------
        t : (n,) sample times, s, uniformly spaced (relative tolerance ``rtol_dt``)
        eta : (n,) elevation at the probe, m (its mean is removed)
        heading : direction the waves travel, rad (going-towards)
        probe_xy : probe position relative to the mean CoG in the hydro frame, m
        omega_min, omega_max : keep only this band (rad/s), e.g. the database's range
        """
        t = np.asarray(t, float)
        eta = np.asarray(eta, float)
        if t.ndim != 1 or eta.shape != t.shape:
            raise WaveRecordError(f"wave record: t and eta must be 1-D of equal length, got {t.shape} and {eta.shape}")
        if t.size < 16:
            raise WaveRecordError(f"wave record has {t.size} samples: too short to reconstruct waves (need >= 16)")
        bad = ~np.isfinite(eta) | ~np.isfinite(t)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise WaveRecordError(
                f"wave record has {int(bad.sum())} NaN/inf samples (first at t = {t[i] if np.isfinite(t[i]) else i} s): "
                "fill or cut the gaps before driving the twin with it (the reconstruction needs an unbroken record)")
        dt = np.diff(t)
        dt0 = float(np.median(dt))
        if dt0 <= 0 or np.any(dt <= 0):
            raise WaveRecordError("wave record: sample times must be strictly increasing")
        off = np.abs(dt - dt0) > rtol_dt * dt0
        if off.any():
            i = int(np.flatnonzero(off)[0])
            raise WaveRecordError(
                f"wave record is not uniformly sampled: {int(off.sum())} gaps/jitter, first between t = {t[i]:.3f} s "
                f"and {t[i + 1]:.3f} s (step {dt[i]:.4f} s vs {dt0:.4f} s); resample it or split it at the gap")
        n = t.size
        spec = np.fft.rfft(eta - eta.mean())
        dw = 2 * math.pi / (n * dt0)
        j = np.arange(spec.size)
        amp = 2.0 * np.conj(spec) / n  # Re(A e^{-i w (t - t0)}) convention
        if n % 2 == 0:
            amp[-1] *= 0.5  # Nyquist bin counted once
        lo = omega_min if omega_min is not None else dw
        hi = omega_max if omega_max is not None else math.pi / dt0
        keep = (j > 0) & (j * dw >= lo - 1e-12) & (j * dw <= hi + 1e-12)
        w = j[keep] * dw
        A = amp[keep]
        k = wavenumber(w, g, water_depth)
        xp, yp = probe_xy
        A0 = A * np.exp(-1j * k * (xp * math.cos(heading) + yp * math.sin(heading)))
        total = float(np.sum(np.abs(amp[1:]) ** 2))
        kept = float(np.sum(np.abs(A) ** 2)) / total if total > 0 else 1.0
        return cls(w, A0, heading, g, water_depth, float(t[0]), True, dw,
                   {"kind": "measured", "probe_xy_m": [float(xp), float(yp)], "dt_s": dt0, "n_samples": n,
                    "variance_kept_fraction": kept})


# ----------------------------------------------------------------------------- time series of sums
def harmonic_series(coef: np.ndarray, omega: np.ndarray, t: np.ndarray, *, uniform: bool = False,
                    d_omega: float = 0.0, chunk: int = 2048) -> np.ndarray:
    """Re sum_i coef[i, c] exp(-i omega_i t) for every time t and channel c; (n_t, n_c).

    Uses an inverse FFT when the frequencies lie on the grid j * d_omega and the times
    are uniform (cost O(N log N)), else a blocked direct sum (cost n_t x n_components).
    """
    coef = np.asarray(coef, complex)
    t = np.asarray(t, float)
    if coef.ndim == 1:
        coef = coef[:, None]
    nc = coef.shape[1]
    if t.size == 0:
        return np.zeros((0, nc))
    if uniform and d_omega > 0 and t.size > 1:
        dt = (t[-1] - t[0]) / (t.size - 1)
        if dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12 * max(1.0, abs(t[-1]))):
            return _fft_series(coef, omega, t[0], dt, t.size, d_omega)
    if njit is not None and t.size >= MIN_ROTATED and omega.size:
        dt = (t[-1] - t[0]) / (t.size - 1)
        if dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12 * max(1.0, abs(t[-1]))):
            return _rotated_series(coef, np.asarray(omega, float), t[0], dt, t.size)
    out = np.empty((t.size, nc))
    for s in range(0, t.size, chunk):
        tt = t[s:s + chunk]
        e = np.exp(-1j * np.outer(tt, omega))
        out[s:s + chunk] = (e @ coef).real
    return out


def _rotated_series(coef, omega, t_start, dt, n_t):
    """Uniform times, any frequencies: exp(-i omega (t_a + r dt)) = exp(-i omega t_a) exp(-i omega dt)^r.

    The phasors are exact at every ANCHOR_EVERY-th sample (numpy exp) and rotated in between (a
    complex product per component and sample, compiled): the rounding grows by ~1e-16 per rotation,
    ~1e-14 of the amplitude before the next anchor, against ~n_components exp calls per sample for
    the direct sum (several times faster at 200 components and 12 channels).
    """
    n_a = (n_t + ANCHOR_EVERY - 1) // ANCHOR_EVERY
    ta = t_start + dt * ANCHOR_EVERY * np.arange(n_a)
    E = np.exp(-1j * np.outer(ta, omega))  # (n_a, n_c)
    rot = np.exp(-1j * omega * dt)
    out = np.empty((n_t, coef.shape[1]))
    _rotate_kernel(np.ascontiguousarray(E.real), np.ascontiguousarray(E.imag), rot.real.copy(), rot.imag.copy(),
                   np.ascontiguousarray(coef.real.T), np.ascontiguousarray(coef.imag.T), ANCHOR_EVERY, out)
    return out


if njit is not None:
    @njit(cache=True, fastmath={"nsz", "arcp", "contract", "reassoc"})
    def _rotate_kernel(Er, Ei, rr, ri, cr, ci, every, out):
        """out[r, c] = sum_i cr[c, i] Re z_i - ci[c, i] Im z_i, z = E[anchor] rot^(r - anchor)."""
        n_t, n_ch = out.shape
        n_c = rr.shape[0]
        zr = np.empty(n_c)
        zi = np.empty(n_c)
        for r in range(n_t):
            if r % every == 0:
                a = r // every
                for i in range(n_c):
                    zr[i] = Er[a, i]
                    zi[i] = Ei[a, i]
            for c in range(n_ch):
                acc = 0.0
                for i in range(n_c):
                    acc += cr[c, i] * zr[i] - ci[c, i] * zi[i]
                out[r, c] = acc
            for i in range(n_c):
                x = zr[i] * rr[i] - zi[i] * ri[i]
                zi[i] = zr[i] * ri[i] + zi[i] * rr[i]
                zr[i] = x


def _fft_series(coef, omega, t_start, dt, n_t, d_omega):
    j = np.rint(omega / d_omega).astype(int)
    if np.any(np.abs(j * d_omega - omega) > 1e-6 * d_omega):
        raise ValueError("frequencies are not on the uniform grid")
    # period of the grid 2 pi / d_omega must be a whole number of samples for a single FFT
    n_period = 2 * math.pi / d_omega / dt
    N = int(round(n_period))
    if abs(N - n_period) > 1e-6 * n_period or N < 2 * (j.max() + 1):
        # fall back: times not commensurate with the grid period (or too coarse)
        return harmonic_series(coef, omega, t_start + dt * np.arange(n_t), chunk=2048)
    shifted = coef * np.exp(-1j * omega * t_start)[:, None]
    spec = np.zeros((N // 2 + 1, coef.shape[1]), complex)
    np.add.at(spec, j, np.conj(shifted))  # Re(c e^{-i w t}) = Re(conj(c) e^{+i w t})
    one = np.fft.irfft(spec, n=N, axis=0) * N * 1.0
    # irfft(X)[n] = (1/N)(X0 + 2 Re sum X_j e^{2 pi i j n / N}) for interior j: undo the factor 2
    one = one / 2.0
    if N % 2 == 0 and j.max() == N // 2:
        raise ValueError("a component sits at the Nyquist frequency of the requested time step")
    reps = int(math.ceil(n_t / N))
    return np.tile(one, (reps, 1))[:n_t] if reps > 1 else one[:n_t]


HEADING_CONVENTIONS = ("going_towards", "coming_from")


def trial_heading_deg(trial: dict) -> float | None:
    """A trial's wave heading (``/trial`` JSON) in the project convention, deg in [0, 360); None if absent.

    ``heading_convention`` (default ``going_towards``) ``coming_from`` means the direction the waves come
    from, measured from the bow towards port: going towards = coming from + 180 deg (docs/conventions.md).
    Raises ValueError for another convention.
    """
    h = trial.get("heading_deg")
    if h is None:
        return None
    hc = trial.get("heading_convention", "going_towards")
    if hc not in HEADING_CONVENTIONS:
        raise ValueError(f"heading_convention {hc!r} is not one of {', '.join(HEADING_CONVENTIONS)}")
    return (float(h) + (180.0 if hc == "coming_from" else 0.0)) % 360.0
