"""Plots of ``vtwin diagnose``: the recording against the twin before and after adding a physical effect.

Every function writes one PNG (parent folders created) and returns its path. Colours and line styles
are the same in every plot:

============  ===================  =========================
series        colour               style
============  ===================  =========================
recorded      black                solid (points: ``o``)
before        tab:red              dashed (points: ``x``)
after         tab:blue             solid (points: ``+``)
============  ===================  =========================

Only matplotlib's Agg canvas is used (no pyplot state, no display): safe in a headless CLI and in
threads. Figure sizes are fixed (no tight bounding box), so a plot's pixel size depends only on the
function and, for :func:`plot_error_bars`, the number of channels.

:func:`crest_amplitudes` is the amplitude counter behind :func:`plot_exceedance`, public for reuse.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vtwin.base.errors import VtwinError

__all__ = ["PlotError", "STYLE", "DPI", "crest_amplitudes", "plot_error_bars", "plot_transfer", "plot_decay",
           "plot_overlay", "plot_exceedance", "plot_amplitude_trend"]

DPI = 110
STYLE = {
    "recorded": {"color": "black", "ls": "-", "marker": "o", "label": "recorded"},
    "before": {"color": "tab:red", "ls": "--", "marker": "x", "label": "twin before"},
    "after": {"color": "tab:blue", "ls": "-", "marker": "+", "label": "twin after"},
}
_OTHER_COLORS = ("tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


class PlotError(VtwinError, ValueError):
    """Data handed to a diagnosis plot is empty, of mismatched lengths or not numeric."""


# ----------------------------------------------------------------------------------------- helpers
def _figure(figsize, nrows=1, *, sharex=False, height_ratios=None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    kw = {"height_ratios": height_ratios} if height_ratios else {}
    axes = fig.subplots(nrows, 1, sharex=sharex, gridspec_kw=kw or None, squeeze=False)[:, 0]
    return fig, axes


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, format="png")
    return path


def _vector(name: str, x, *, complex_ok=False, n=None, allow_nan=True) -> np.ndarray:
    """A 1-D, non-empty numeric array (length ``n`` if given), else :class:`PlotError`."""
    try:
        a = np.asarray(x, dtype=complex if complex_ok else float)
    except (TypeError, ValueError):
        kind = "complex" if complex_ok else "real"
        raise PlotError(f"{name} is not a {kind} numeric array; pass numbers") from None
    if a.ndim != 1:
        raise PlotError(f"{name} has shape {a.shape}; pass a 1-D array")
    if a.size == 0:
        raise PlotError(f"{name} is empty; pass at least one sample")
    if n is not None and a.size != n:
        raise PlotError(f"{name} has {a.size} samples but the abscissa has {n}; pass arrays of equal length")
    if not allow_nan and not np.all(np.isfinite(a)):
        raise PlotError(f"{name} contains NaN or infinite values; drop or interpolate them first")
    return a


def _series(x, recorded, before, after, *, complex_ok=False, xname="t_s"):
    x = _vector(xname, x)
    n = x.size
    out = {"recorded": _vector("recorded", recorded, complex_ok=complex_ok, n=n),
           "before": _vector("before", before, complex_ok=complex_ok, n=n)}
    if after is not None:
        out["after"] = _vector("after", after, complex_ok=complex_ok, n=n)
    return x, out


def _line(ax, key, x, y, **kw):
    s = STYLE[key]
    ax.plot(x, y, color=s["color"], ls=s["ls"], label=s["label"], lw=kw.pop("lw", 1.2), **kw)


def _finish(ax, *, xlabel, ylabel, title=None, legend=True):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=8)


# ----------------------------------------------------------------------------------------- amplitudes
def crest_amplitudes(y) -> np.ndarray:
    """Amplitude of every wave of a signal, counted by zero up-crossings.

    The mean is removed, the zero up-crossings are located (sample ``i`` below zero, sample ``i + 1``
    at or above it) and each wave's amplitude is the largest absolute value from the first sample
    after one up-crossing up to the sample before the next. The parts before the first and after the
    last up-crossing are incomplete waves and are not counted.

    Parameters
    ----------
    y : array_like, shape (n,)
        Uniformly or non-uniformly sampled signal (any unit), finite.

    Returns
    -------
    numpy.ndarray
        Amplitudes (unit of ``y``), one per complete wave, in time order; empty if the signal has
        fewer than two up-crossings.

    Raises
    ------
    PlotError
        ``y`` is not 1-D, has fewer than 2 samples or contains NaN/inf.
    """
    y = _vector("y", y, allow_nan=False)
    if y.size < 2:
        raise PlotError(f"y has {y.size} sample; pass at least 2 samples to count zero up-crossings")
    y = y - y.mean()
    start = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0)) + 1  # first sample of each wave
    if start.size < 2:
        return np.empty(0)
    return np.maximum.reduceat(np.abs(y), start)[:-1]  # last segment runs to the end: incomplete


# ----------------------------------------------------------------------------------------- plots
def plot_error_bars(path, before: dict[str, float], after: dict[str, float], *, title: str,
                    max_channels: int = 40) -> Path:
    """Grouped horizontal bars of the NRMSE per channel, twin before and after.

    Parameters
    ----------
    path : path-like
        PNG written.
    before, after : dict of str to float
        Channel -> normalised RMS error (-) of the twin before / after. A channel missing from one of
        them (or NaN) has no bar there.
    title : str
        Plot title.
    max_channels : int, optional
        At most this many channels are drawn, the worst ``before`` first (sorted descending, NaN
        last); the title then says how many were dropped.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if not isinstance(before, dict) or not isinstance(after, dict):
        raise PlotError("before and after must be dicts channel -> NRMSE")
    if max_channels < 1:
        raise PlotError(f"max_channels={max_channels}; pass at least 1")
    names = list(before) + [k for k in after if k not in before]
    if not names:
        raise PlotError("no channels: before and after are both empty; pass at least one channel")

    def val(d, k, which):
        try:
            return float(d.get(k, math.nan))
        except (TypeError, ValueError):
            raise PlotError(f"{which}[{k!r}] = {d.get(k)!r} is not a number") from None

    b = np.array([val(before, k, "before") for k in names])
    a = np.array([val(after, k, "after") for k in names])
    order = sorted(range(len(names)), key=lambda i: (math.isnan(b[i]), -b[i] if not math.isnan(b[i]) else 0.0))
    dropped = max(0, len(names) - max_channels)
    order = order[:max_channels]
    names, b, a = [names[i] for i in order], b[order], a[order]
    if dropped:
        title = f"{title} (worst {max_channels} of {max_channels + dropped} channels; {dropped} not shown)"

    n = len(names)
    fig, (ax,) = _figure((8.0, max(3.0, 0.32 * n + 1.6)))
    yy = np.arange(n)
    h = 0.38
    ax.barh(yy - h / 2, b, height=h, color=STYLE["before"]["color"], label=STYLE["before"]["label"],
            hatch="//", edgecolor="white", linewidth=0)
    ax.barh(yy + h / 2, a, height=h, color=STYLE["after"]["color"], label=STYLE["after"]["label"])
    ax.set_yticks(yy, names, fontsize=7 if n > 15 else 9)
    ax.invert_yaxis()  # worst channel at the top
    ax.set_xlim(left=0.0)
    _finish(ax, xlabel="NRMSE [-]", ylabel="channel", title=title)
    return _save(fig, path)


def plot_transfer(path, omega_rad_s, recorded, before, after=None, *, coherence=None, title: str,
                  ylabel: str = "gain") -> Path:
    """Transfer functions: gain and phase of the recorded and twin responses against frequency.

    Parameters
    ----------
    path : path-like
        PNG written.
    omega_rad_s : array_like, shape (n,)
        Angular frequencies (rad/s).
    recorded, before, after : array_like of complex, shape (n,)
        Transfer functions (response per unit input, in the unit of ``ylabel``); ``after`` optional.
    coherence : array_like, shape (n,), optional
        Coherence (-) of the recorded estimate, drawn grey on a right-hand axis of the gain plot.
    title : str
        Plot title.
    ylabel : str, optional
        Label of the gain axis, with its unit (e.g. ``"roll / wave slope [deg/deg]"``).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    w, ser = _series(omega_rad_s, recorded, before, after, complex_ok=True, xname="omega_rad_s")
    coh = None if coherence is None else _vector("coherence", coherence, n=w.size)
    fig, (ax_g, ax_p) = _figure((8.0, 6.0), 2, sharex=True, height_ratios=[3, 2])
    for key, h in ser.items():
        _line(ax_g, key, w, np.abs(h))
        _line(ax_p, key, w, np.degrees(np.angle(h)))
    ax_g.set_ylim(bottom=0.0)
    _finish(ax_g, xlabel="", ylabel=f"|H| {ylabel}", title=title, legend=False)
    handles, labels = ax_g.get_legend_handles_labels()
    if coh is not None:
        ax_c = ax_g.twinx()
        (lc,) = ax_c.plot(w, coh, color="grey", lw=0.9, alpha=0.8, label="coherence")
        ax_c.set_ylim(0.0, 1.05)
        ax_c.set_ylabel("coherence [-]", color="grey")
        ax_c.tick_params(axis="y", colors="grey")
        handles.append(lc)
        labels.append("coherence")
    ax_g.legend(handles, labels, fontsize=8)
    ax_p.set_ylim(-185.0, 185.0)
    ax_p.set_yticks([-180, -90, 0, 90, 180])
    _finish(ax_p, xlabel="omega [rad/s]", ylabel="phase [deg]", legend=False)
    return _save(fig, path)


def plot_decay(path, t_s, recorded, before, after=None, *, title: str, ylabel: str = "roll [deg]",
               scale: float = 180 / math.pi) -> Path:
    """Free-decay curves: recorded and twin responses against time.

    Parameters
    ----------
    path : path-like
        PNG written.
    t_s : array_like, shape (n,)
        Time (s), shared by all series.
    recorded, before, after : array_like, shape (n,)
        Responses in SI (rad for roll); multiplied by ``scale`` for display. ``after`` optional.
    title : str
        Plot title.
    ylabel : str, optional
        Label with the displayed unit.
    scale : float, optional
        Display factor (default rad -> deg).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    t, ser = _series(t_s, recorded, before, after)
    fig, (ax,) = _figure((8.0, 4.5))
    for key, y in ser.items():
        _line(ax, key, t, y * scale)
    ax.axhline(0.0, color="0.6", lw=0.6)
    _finish(ax, xlabel="time [s]", ylabel=ylabel, title=title)
    return _save(fig, path)


def plot_overlay(path, t_s, recorded, before, after=None, *, title: str, ylabel: str,
                 window_s: float | None = None) -> Path:
    """Time-series overlay of the recording and the twin.

    Parameters
    ----------
    path : path-like
        PNG written.
    t_s : array_like, shape (n,)
        Time (s), shared by all series, increasing.
    recorded, before, after : array_like, shape (n,)
        Values in the unit named by ``ylabel`` (NaN: gap). ``after`` optional.
    title : str
        Plot title.
    ylabel : str
        Label with unit.
    window_s : float, optional
        Show only the last ``window_s`` seconds; default the whole record.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    t, ser = _series(t_s, recorded, before, after)
    if window_s is not None:
        if not (window_s > 0.0):
            raise PlotError(f"window_s={window_s}; pass a positive number of seconds or None")
        keep = t >= t[-1] - float(window_s)
        t, ser = t[keep], {k: v[keep] for k, v in ser.items()}
    fig, (ax,) = _figure((10.0, 4.0))
    for key, y in ser.items():
        _line(ax, key, t, y, lw=0.9)
    _finish(ax, xlabel="time [s]", ylabel=ylabel, title=title)
    return _save(fig, path)


def plot_exceedance(path, series: dict, *, title: str, xlabel: str = "roll amplitude [deg]",
                    scale: float = 180 / math.pi) -> Path:
    """Probability of exceedance of the wave-by-wave amplitudes, with the Rayleigh law of the recording.

    Amplitudes are counted with :func:`crest_amplitudes`. The ``k``-th largest of ``n`` amplitudes
    is plotted at probability ``k / (n + 1)`` (Weibull plotting position, never 0 on the log axis).
    The Rayleigh exceedance ``exp(-a^2 / (2 sigma^2))`` uses the variance of the ``'recorded'``
    series (thin black dotted; not drawn if there is no ``'recorded'`` series).

    Parameters
    ----------
    path : path-like
        PNG written.
    series : dict of str to array_like
        Label -> signal in SI (rad for roll). Keys ``'recorded'``, ``'before'`` and ``'after'`` get
        the standard colours, other labels the next colours of the tab palette.
    title : str
        Plot title.
    xlabel : str, optional
        Label with the displayed unit.
    scale : float, optional
        Display factor (default rad -> deg).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if not isinstance(series, dict) or not series:
        raise PlotError("series is empty; pass a dict label -> signal, e.g. {'recorded': y, 'before': y1}")
    amps, sigma = {}, None
    for label, y in series.items():
        y = _vector(f"series[{label!r}]", y, allow_nan=False)
        a = crest_amplitudes(y) * abs(scale)
        if a.size == 0:
            raise PlotError(f"series[{label!r}] has no complete wave (fewer than 2 zero up-crossings); "
                            "pass a longer record")
        amps[label] = np.sort(a)[::-1]
        if label == "recorded":
            sigma = float(np.std(y)) * abs(scale)
    fig, (ax,) = _figure((7.0, 4.8))
    k_other = 0
    for label, a in amps.items():
        p = np.arange(1, a.size + 1) / (a.size + 1)
        if label in STYLE:
            s = STYLE[label]
            ax.step(a, p, where="post", color=s["color"], ls=s["ls"], lw=1.2, label=f"{s['label']} (n={a.size})")
        else:
            ax.step(a, p, where="post", color=_OTHER_COLORS[k_other % len(_OTHER_COLORS)], lw=1.2,
                    label=f"{label} (n={a.size})")
            k_other += 1
    a_max = max(float(a[0]) for a in amps.values())
    if sigma is not None and sigma > 0.0:
        aa = np.linspace(0.0, a_max * 1.05, 200)
        ax.plot(aa, np.exp(-aa**2 / (2 * sigma**2)), color="black", ls=":", lw=0.8,
                label=f"Rayleigh, sigma of recorded = {sigma:.3g}")
    n_min = min(a.size for a in amps.values())
    ax.set_yscale("log")
    ax.set_ylim(min(0.5 / (n_min + 1), 0.5 / max(a.size + 1 for a in amps.values())), 1.0)
    ax.set_xlim(0.0, a_max * 1.05)
    _finish(ax, xlabel=xlabel, ylabel="probability of exceedance [-]", title=title)
    return _save(fig, path)


def plot_amplitude_trend(path, x, recorded, before, after=None, *, xlabel: str, ylabel: str,
                         title: str) -> Path:
    """Response per unit wave against wave level, one point per record (e.g. roll gain against Hs).

    Parameters
    ----------
    path : path-like
        PNG written.
    x : array_like, shape (n,)
        Wave level of each record (unit in ``xlabel``, e.g. Hs in m).
    recorded, before, after : array_like, shape (n,)
        Response per unit wave of each record (unit in ``ylabel``; NaN: not drawn). ``after`` optional.
    xlabel, ylabel : str
        Axis labels with units.
    title : str
        Plot title.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    xv, ser = _series(x, recorded, before, after, xname="x")
    fig, (ax,) = _figure((7.0, 4.5))
    for key, y in ser.items():
        s = STYLE[key]
        ax.plot(xv, y, ls="none", marker=s["marker"], color=s["color"], label=s["label"],
                ms=6 if key == "recorded" else 7, mfc="none" if key == "recorded" else None)
    _finish(ax, xlabel=xlabel, ylabel=ylabel, title=title)
    return _save(fig, path)
