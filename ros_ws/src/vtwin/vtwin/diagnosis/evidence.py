"""Evidence in plain words from the mismatch map (:class:`vtwin.diagnosis.locate.LocateResult`).

The phrases several effects of the library quote for their documented signature (decay period and
damping against amplitude, gain trend with the sea state, Rayleigh tail); each effect's ``evidence``
(:mod:`vtwin.diagnosis.effects`) picks the ones its signature names.  Each function returns a list of
zero or one line.
"""

from __future__ import annotations

__all__ = ["fmt", "roll_period_ratio", "roll_damping_difference", "decay_damping_trend", "gain_trend",
           "non_rayleigh_tails"]


def fmt(ms, n=3) -> str:
    """The first ``n`` mismatches as "trial channel metric value (+-sd)"."""
    return "; ".join(f"{m.trial or 'all trials'} {m.channel} {m.metric} {m.value:.4g} (+-{m.uncertainty:.2g})"
                     for m in ms[:n])


def roll_period_ratio(lr) -> list:
    pr = list(lr.select(metric="period_ratio", channel="roll"))
    if not pr:
        return []
    vals = [m.value for m in pr]
    return [f"roll decay period ratio recorded/twin {', '.join(f'{v:.4f}' for v in vals)} over "
            f"{', '.join(m.regime for m in pr)} ({sum(m.significant for m in pr)} of {len(pr)} significant)"]


def roll_damping_difference(lr) -> list:
    dd = list(lr.select(metric="damping_diff", channel="roll"))
    if not dd:
        return []
    return ["roll damping ratio recorded minus twin " + ", ".join(f"{m.value:+.4f} ({m.regime})" for m in dd)]


def _trends(lr):
    at = list(lr.select(metric="amplitude_trend", channel="roll"))
    return [m for m in at if m.regime == "all"], [m for m in at if m.regime != "all"]


def decay_damping_trend(lr) -> list:
    decay_trend = _trends(lr)[1]
    if not decay_trend:
        return []
    s = [m for m in decay_trend if m.significant]
    return [f"recorded decay damping grows with amplitude in {len(s)} of {len(decay_trend)} decays"
            + (f" ({fmt(s)})" if s else "")]


def gain_trend(lr) -> list:
    trend = _trends(lr)[0]
    if not trend:
        return []
    g = trend[0]
    word = "falls" if g.value < 0 else "grows"
    return [f"roll gain ratio recorded/twin {word} with the wave level: power-law slope {g.value:+.3f} "
            f"(+-{g.uncertainty:.2g}){'' if g.significant else ', not significant'}"]


def non_rayleigh_tails(lr) -> list:
    tails = list(lr.select(metric="tail", channel="roll"))
    if not tails:
        return []
    s = [m for m in tails if m.significant]
    return [f"roll amplitudes non-Rayleigh (twin Rayleigh) in {len(s)} of {len(tails)} wave trials"]
