"""Stream a time-domain run of the twin into a ``recording/1`` rosbag2 directory.

The adapter between :meth:`vtwin.dynamics.timedomain.TimeDomainTwin.simulate` (its ``sink`` chunks) and
:class:`vtwin_recording.recording.RecordingWriter`: per chunk :func:`vtwin.dynamics.live.schema_samples` gives the
point kinematics (IMU specific force and body rates at every named point), the CoG twist, the
wave probes and the relative wave elevation at every watch point, as the live simulator node
publishes them.
"""

from __future__ import annotations

from vtwin.dynamics.live import schema_samples, watch_point_xy

from vtwin_recording.recording import RecordingWriter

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
                             watch_points=watch_point_xy(model), overwrite=overwrite)

    def sink(chunk):
        smp = schema_samples(model, chunk, waves, probes, ramp_s=ramp_s)
        writer.write_chunk(smp.t_s, pose6=smp.pose6, twist6=smp.twist6, imu=smp.imu, probes=smp.probes,
                           relative=smp.relative)

    return writer, sink
