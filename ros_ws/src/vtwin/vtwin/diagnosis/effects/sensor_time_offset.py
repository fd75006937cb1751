"""A sensor time offset: one sensor's clock is offset from the others (a logging delay).

Vessel file: ``sensors.time_offsets_s.<sensor>`` (added).  Fit: the stream's lag behind the median IMU
from the data alone where it measures the roll rate, else its channels' lag behind the twin less the lag
common to all sensors.  A campaign conceals it by delaying the sensor's recorded channels (``pose`` and
``twist`` for the sensor ``pose``, ``imu/<point>`` for an IMU).
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, Parameter
from vtwin.diagnosis.workspace import Fit, Hypothesis, channel_group


def _time_offset(doc, p):
    s = doc.get("sensors") or {}
    doc["sensors"] = s
    offs = s.get("time_offsets_s") or {}
    s["time_offsets_s"] = offs
    offs[str(p["sensor"])] = round(float(offs.get(str(p["sensor"]), 0.0)) + float(p["offset_s"]), 6)
    return doc


def recorded_channels_of(sensor: str) -> tuple:
    """The recorded channels (``vtwin_recording.campaign``'s delays) a sensor of the vessel file logs."""
    return ("pose", "twist") if sensor == "pose" else (f"imu/{sensor}",)


def _evidence(lr, fit) -> list:
    if fit is None:
        return []
    g = fit.params.get("sensor")
    lags = [m for m in lr.select(metric="lag_s") if channel_group(m.channel) == g]
    if not lags:
        return []
    return [f"lag of {g}'s channels behind the twin: median {np.median([m.value for m in lags]):+.3f} s "
            f"over {len(lags)} channel-trials (common lag {fit.params.get('common_lag_s', 0):+.3f} s)"]


class SensorTimeOffset(Hypothesis):
    """One sensor's clock.  Where the stream measures the roll rate (an IMU's gyro, the pose's roll), its
    lag behind the median IMU from the data alone (:func:`vtwin.signals.clocks.stream_lags`, per trial; the spread
    over trials sets the uncertainty); otherwise its channels' lags behind the twin, less the lag common to
    all sensors (a common lag is the twin's phase, not a clock)."""

    effect = "sensor_time_offset"
    recipe = staticmethod(_time_offset)

    def __init__(self, ws, base, sensor):
        super().__init__(ws, base)
        self.sensor = sensor

    def channels(self, c):
        return channel_group(c) == self.sensor

    def _data_lags(self, names):
        """This stream's lag behind the median IMU in each trial, from the data alone (vtwin.signals.clocks: the
        roll rate every IMU and the pose measure), corrected for the lag the twin already carries."""
        prior = float(self.base.model.vessel.sensor_time_offsets.get(self.sensor, 0.0))
        out = []
        for n in names:
            lag = self.ws.stream_lags(n).get(self.sensor)
            if lag is not None:
                out.append((lag[0] - prior, lag[1], n))
        return out

    def fit(self, names):
        ws, v = self.ws, self.base
        data = self._data_lags(names)
        if data:  # measured between the streams, the twin's own phase errors do not enter
            lags = np.array([d[0] for d in data])
            off = float(np.median(lags))
            sd = max(float(np.std(lags, ddof=1) / math.sqrt(lags.size)) if lags.size > 1 else 0.0,
                     float(np.median([d[1] for d in data])))
            prior = float(v.model.vessel.sensor_time_offsets.get(self.sensor, 0.0))
            doc = self._doc({"sensor": self.sensor, "offset_s": off})
            return Fit({"sensor": self.sensor, "offset_s": off, "total_offset_s": prior + off},
                        {"offset_s": sd}, doc, abs(off) / sd if sd > 0 else math.nan,
                        [f"lag behind the median IMU from the data alone (roll rate of each stream) in "
                         f"{len(data)} trial(s): {', '.join(f'{d[0]:+.3f} s' for d in data)}"])
        own, common = [], []
        for n in names:
            for c, item in ws.lags(v, n).items():
                (own if channel_group(c) == self.sensor else common).append(item)
        if not own or not common:
            return None

        def wmean(items):
            x = np.array([i[0] for i in items])
            w = 1 / np.array([i[1] for i in items]) ** 2
            m = float(np.sum(w * x) / np.sum(w))
            # trial-to-trial scatter, not the optimistic per-channel errors, sets the uncertainty
            by_trial = {}
            for lag, _, n in items:
                by_trial.setdefault(n, []).append(lag)
            tm = np.array([np.median(v) for v in by_trial.values()])
            se = float(np.std(tm, ddof=1) / math.sqrt(tm.size)) if tm.size > 1 else math.sqrt(1 / np.sum(w))
            return m, max(se, math.sqrt(1 / np.sum(w)))
        mo, so = wmean(own)
        mc_med = float(np.median([i[0] for i in common]))
        _, sc = wmean(common)
        off = mo - mc_med
        sd = math.hypot(so, sc)
        prior = float(v.model.vessel.sensor_time_offsets.get(self.sensor, 0.0))
        doc = self._doc({"sensor": self.sensor, "offset_s": off})
        return Fit({"sensor": self.sensor, "offset_s": off, "total_offset_s": prior + off,
                     "common_lag_s": mc_med}, {"offset_s": sd}, doc, abs(off) / sd if sd > 0 else math.nan,
                    [f"lag common to the other sensors {mc_med:+.3f} s (the twin's own phase; not a clock)"])

    @property
    def label(self):
        return f"{self.effect}:{self.sensor}"


def _hypotheses(ws, base) -> list:
    """One per sensor (the pose, each IMU) of the recording."""
    groups = {channel_group(c) for ch in ws.chan.values() for c in ch}
    return [SensorTimeOffset(ws, base, g) for g in sorted(groups)]


EFFECT = Effect(
    "sensor_time_offset", 80,
    "one sensor's clock is offset from the others (a logging delay)",
    "one sensor's channels lag (or lead) the twin by the same time at every frequency and in every trial, "
    "while the other channels do not",
    parameters=(Parameter("sensor", "", "the sensor: a point of the vessel file (an IMU) or \"pose\""),
                Parameter("offset_s", "s", "its delay: it reports at t what happened at t - offset", (None, None)),
                Parameter("total_offset_s", "s", "the file's offset plus this (reported)", required=False)),
    recipe=_time_offset,
    hypotheses=_hypotheses,
    evidence=_evidence,
    kind="sensor",
    conceal=Concealment(vessel_file=False, required=("sensor", "offset_s"),
                        delays=lambda p: {c: float(p["offset_s"]) for c in recorded_channels_of(str(p["sensor"]))}),
)
