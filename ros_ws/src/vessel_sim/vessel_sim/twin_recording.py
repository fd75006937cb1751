"""Stream a time-domain run of the twin into a ``recording/1`` rosbag2 directory.

The adapter between :meth:`vtwin.timedomain.TimeDomainTwin.simulate` (its ``sink`` chunks) and
:class:`vessel_sim.recording.RecordingWriter`: per chunk it computes the point kinematics
(IMU specific force and body rates at every named point), the CoG twist and the wave probes.
"""

from __future__ import annotations

import numpy as np

from vtwin.timedomain import point_kinematics, wave_ramp

from .recording import RecordingWriter

DEFAULT_PROBES = {"origin": (0.0, 0.0)}


def recording_sink(path, model, waves, trial: dict, *, probes: dict | None = None, overwrite: bool = False,
                   ramp_s: float = 0.0):
    """(writer, sink) for ``simulate(..., sink=sink)``; close the writer after the run.

    ``ramp_s``: the run's wave ramp-in, applied to the recorded probe elevations too, so that the
    recording's waves are the waves that drove it.
    """
    probes = dict(DEFAULT_PROBES if probes is None else probes)
    names = list(model.vessel.points)
    writer = RecordingWriter(path, vessel_yaml=model.vessel.text, trial=trial, points=names, probes=probes,
                             overwrite=overwrite)

    def sink(chunk):
        t = chunk["t"]
        y = chunk["y"]
        x, v, a = y[:, :6], y[:, 6:12], chunk["a"]
        imu = {}
        for n in names:
            k = point_kinematics(model, model.vessel.points[n], x, v, a)
            imu[n] = (k["specific_force"], k["body_rates"])
        # body rates are the same at every point of a rigid hull
        rates = next(iter(imu.values()))[1] if imu else point_kinematics(
            model, model.vessel.loading.cog, x, v, a)["body_rates"]
        twist = np.hstack([v[:, :3], rates])
        pr = {}
        for n, (px, py) in probes.items():
            if waves is None:
                pr[n] = np.zeros_like(t)
            else:
                pr[n] = waves.elevation(t, px, py) * wave_ramp(t - waves.t0, ramp_s)
        writer.write_chunk(t, pose6=x, twist6=twist, imu=imu, probes=pr)

    return writer, sink
