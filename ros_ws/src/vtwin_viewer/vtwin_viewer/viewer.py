"""Rerun viewer of the twin: the hull moving with the pose, point accelerations, criteria and operability.

No rclpy here: :class:`RerunLogger` turns samples of the ``recording/1`` topics into Rerun entities,
:func:`to_rerun` converts a recording into an ``.rrd`` file, :func:`serve_web` serves an ``.rrd`` or a
live stream in the Rerun web viewer on 127.0.0.1. The ROS node (:mod:`vtwin_viewer.viewer_node`) feeds
the same logger from subscriptions.

Entity tree (all SI unless the name says otherwise)::

    /world                                 ViewCoordinates RIGHT_HAND_Z_UP: the hydro frame (x fwd, y port, z up,
                                           origin in the still water surface above the CoG at rest)
    /world/water                           static grid lines in the still water plane z = 0
    /world/vessel                          Transform3D per pose sample: CoG at (x, y, z_G + z), R = Rz Ry Rx
    /world/vessel/body                     static Transform3D from the body frame of the vessel file (x from
                                           the AP, z from the baseline) to CoG-centred ship axes: R0 (r - cog)
    /world/vessel/body/hull                static Mesh3D (body frame)
    /world/vessel/body/points/<point>      static Points3D with the point's label (body frame)
    /world/vessel/acc/<point>              Arrows3D: acc_ship = f - (0, 0, g) at the point, ship axes, scaled
    /motions/<dof>                         Scalars: surge_m, sway_m, heave_m, roll_deg, pitch_deg, yaw_deg
    /acceleration/<point>/<x|y|z>          Scalars: acc_ship components (m/s^2)
    /diagnostics/utilisation/<mode>/<criterion>/<location>   Scalars: value / limit (-)
    /diagnostics/msi/<mode>/<criterion>/<location>           Scalars: motion sickness incidence (percent)
    /diagnostics/log                       TextLog: level changes of the monitor's statuses
    /operability/polar/...                 2D polar: predicted utilisation vs wave heading per mode, 1.0 ring
    /operability/summary                   TextDocument (markdown): go / no-go per mode
    /info                                  static TextDocument: vessel and trial

Time: one timeline, ``sim_time`` (a duration, s), = header stamp minus the recording's
``start_time_ns`` (0 for simulation-time stamps), the convention of :func:`vtwin_recording.recording.read_recording`.
Fixed things (hull, markers, grids, series names) are logged static.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from vtwin.base.errors import VtwinError
from vtwin.hydro.vessel import vessel_from_text

from vtwin_recording import topics as T

__all__ = ["TIMELINE", "ViewerError", "RerunLogger", "blueprint", "downsample_stride",
           "ToRerunResult", "to_rerun", "WebViewer", "serve_web", "spawn_viewer", "polar_xy"]

LOG = logging.getLogger(__name__)

TIMELINE = "sim_time"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
MSI_STATISTICS = ("msi_ohanlon", "msi_iso")
LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
_RR_LEVEL = {0: "INFO", 1: "WARN", 2: "ERROR", 3: "DEBUG"}
_PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189), (140, 86, 75), (227, 119, 194),
            (127, 127, 127), (188, 189, 34), (23, 190, 207)]
_AXIS_COLORS = {"x": (230, 80, 80), "y": (80, 190, 80), "z": (80, 120, 240)}
POLAR_RINGS = (0.5, 1.0, 1.5, 2.0)  # utilisation rings drawn in the polar (-); 1.0 is the limit
POLAR_BOUND = 2.3  # half-width of the polar view (-): rings up to 2.0 plus their labels


class ViewerError(VtwinError):
    """The viewer cannot be started or a recording cannot be converted."""


def _part(name) -> str:
    return rr.escape_entity_path_part(str(name))


def _times(t_s) -> np.ndarray:
    return np.atleast_1d(np.asarray(t_s, dtype=float))


def polar_xy(headings_deg, radius) -> np.ndarray:
    """Screen coordinates of a polar operability diagram (2D view, y down), bow up.

    A heading is the direction the waves travel towards (project convention: from +x towards +y,
    180 deg = head seas); it is drawn on the side the waves come from, in ship axes seen from
    above (forward = up, port = left): 180 deg (head seas) at the top, 0 deg (following) at the
    bottom, 90 deg (waves from starboard) on the right. ``vtwin.ops.operability.polar_plot`` draws the
    same way.

    Parameters
    ----------
    headings_deg : array_like
        Wave headings (deg).
    radius : array_like
        Radius of each point (utilisation, -), broadcast against ``headings_deg``.

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` screen x (right) and y (down).
    """
    b = np.deg2rad(np.asarray(headings_deg, dtype=float))
    r = np.asarray(radius, dtype=float)
    return np.column_stack(np.broadcast_arrays(r * np.sin(b), r * np.cos(b)))


def _field(obj, name, default=None):
    if isinstance(obj, dict):
        return obj.get(name, default)
    return getattr(obj, name, default)


def _status_fields(s) -> tuple[str, int, str, dict]:
    """(name, level, message, values) of a DiagnosticStatus (rclpy, rosbags or a plain dict)."""
    level = _field(s, "level", 0)
    if isinstance(level, (bytes, bytearray)):
        level = level[0] if level else 0
    values = _field(s, "values", {}) or {}
    if not isinstance(values, dict):
        values = {_field(kv, "key"): _field(kv, "value") for kv in values}
    return str(_field(s, "name", "")), int(level), str(_field(s, "message", "") or ""), values


def _float(text) -> float | None:
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def blueprint() -> rrb.Blueprint:
    """The viewer layout: 3D scene, polar and go/no-go on the left; time series on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(name="Vessel", origin="/world",
                                  eye_controls=rrb.EyeControls3D(position=(-90.0, -105.0, 60.0),
                                                                 look_target=(0.0, 0.0, 5.0),
                                                                 eye_up=(0.0, 0.0, 1.0))),
                rrb.Horizontal(
                    rrb.Spatial2DView(name="Operability polar (utilisation vs wave heading)",
                                      origin="/operability/polar",
                                      visual_bounds=rrb.VisualBounds2D(x_range=(-POLAR_BOUND, POLAR_BOUND),
                                                                       y_range=(-POLAR_BOUND, POLAR_BOUND))),
                    rrb.Tabs(rrb.TextDocumentView(name="Go / no-go", origin="/operability/summary"),
                             rrb.TextLogView(name="Status changes", origin="/diagnostics/log"),
                             rrb.TextDocumentView(name="Vessel and trial", origin="/info")),
                    column_shares=[1.0, 1.0]),
                row_shares=[3.0, 2.0]),
            rrb.Vertical(
                rrb.TimeSeriesView(name="Motions (m, deg)", origin="/motions"),
                rrb.Tabs(rrb.TimeSeriesView(name="Point accelerations acc_ship (m/s²)", origin="/acceleration"),
                         rrb.TimeSeriesView(name="Relative wave elevation at watch points (m)",
                                            origin="/relative_elevation")),
                rrb.TimeSeriesView(name="Criteria utilisation (value / limit)", origin="/diagnostics/utilisation"),
                rrb.TimeSeriesView(name="Motion sickness incidence (%)", origin="/diagnostics/msi")),
            column_shares=[1.3, 1.0]),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=True,
    )


class RerunLogger:
    """Log the twin's topics into one Rerun recording stream.

    Parameters
    ----------
    recording_stream : rerun.RecordingStream
        Stream written to (every call passes it as ``recording=``; nothing uses the global stream).
    arrow_scale_s2 : float, optional
        Length of an acceleration arrow per m/s^2 (m per m/s^2 = s^2); default 0.1 x the vessel's
        Lpp once :meth:`log_vessel` ran (12.5 m per m/s^2 for a 125 m hull), else 10.
    gravity : float, optional
        g (m/s^2) removed from the specific force; default the vessel's, else 9.81.

    Notes
    -----
    Every ``log_*`` method takes either one sample (scalar ``t_s``) or a batch (``t_s`` of shape (n,)
    with leading dimension n on the data), sent with ``send_columns``.
    """

    def __init__(self, recording_stream: rr.RecordingStream, *, arrow_scale_s2: float | None = None,
                 gravity: float | None = None):
        self.rec = recording_stream
        self.arrow_scale_s2 = arrow_scale_s2
        self.gravity = gravity
        self.z_cog = 0.0  # height of the CoG above the still water surface at rest (m)
        self.point_offsets: dict[str, np.ndarray] = {}  # CoG -> point in ship axes (m)
        self._named: set[str] = set()
        self._levels: dict[str, int] = {}
        self._mode_colors: dict[str, tuple] = {}
        self._polar_grid = False

    # ------------------------------------------------------------------------------ helpers
    def _scale(self) -> float:
        return 10.0 if self.arrow_scale_s2 is None else float(self.arrow_scale_s2)

    def _g(self, g) -> float:
        if g is not None:
            return float(g)
        return 9.81 if self.gravity is None else float(self.gravity)

    def _name(self, path: str, name: str, color=None) -> None:
        if path not in self._named:
            self._named.add(path)
            kw = {"colors": [color]} if color is not None else {}
            rr.log(path, rr.SeriesLines(names=name, **kw), static=True, recording=self.rec)

    def _scalars(self, path: str, t: np.ndarray, values, name: str, color=None) -> None:
        self._name(path, name, color)
        values = np.asarray(values, dtype=float).reshape(-1)
        if len(t) == 1:
            rr.set_time(TIMELINE, duration=float(t[0]), recording=self.rec)
            rr.log(path, rr.Scalars(values[0]), recording=self.rec)
        else:
            rr.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                            columns=rr.Scalars.columns(scalars=values), recording=self.rec)

    def _mode_color(self, mode: str) -> tuple:
        if mode not in self._mode_colors:
            self._mode_colors[mode] = _PALETTE[len(self._mode_colors) % len(_PALETTE)]
        return self._mode_colors[mode]

    # ------------------------------------------------------------------------------ static
    def log_vessel(self, vessel, mesh=None) -> None:
        """Hull mesh and point markers (static, body frame) and the frames above them.

        Parameters
        ----------
        vessel : vtwin.hydro.vessel.Vessel
            The vessel in force (points, loading.cog, drafts, Lpp).
        mesh : vtwin.hydro.mesh.PanelMesh, optional
            Hull mesh in the body frame; default :func:`vtwin.hydro.hull.hull_mesh` of the vessel.
            ``False`` draws no hull (points and frames only).
        """
        R0, t0 = vessel.equilibrium_transform()
        cog = np.asarray(vessel.loading.cog, dtype=float)
        cog_e = R0 @ cog + t0
        self.z_cog = float(cog_e[2])
        if self.arrow_scale_s2 is None:
            self.arrow_scale_s2 = 0.1 * float(vessel.lpp)
        if self.gravity is None:
            self.gravity = float(vessel.environment.gravity)
        rec = self.rec
        rr.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)
        half = float(vessel.lpp)
        ticks = np.linspace(-half, half, 11)
        lines = [[[x, -half, 0.0], [x, half, 0.0]] for x in ticks] + [[[-half, y, 0.0], [half, y, 0.0]] for y in ticks]
        rr.log("/world/water", rr.LineStrips3D(lines, colors=[(90, 150, 200)], radii=0.08), static=True,
               recording=rec)
        rr.log("/world/vessel", rr.TransformAxes3D(axis_length=0.15 * half), static=True, recording=rec)
        rr.log("/world/vessel/body", rr.Transform3D(translation=-(R0 @ cog), mat3x3=R0), static=True,
               recording=rec)
        if mesh is None:
            from vtwin.hydro.hull import hull_mesh

            mesh = hull_mesh(vessel)
        if mesh is not False:
            tri = mesh.triangles()  # (k, 3, 3) vertex coordinates, degenerate triangles dropped
            normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            # unshared vertices: flat shading keeps the hard chines and deck edge visible
            rr.log("/world/vessel/body/hull",
                   rr.Mesh3D(vertex_positions=tri.reshape(-1, 3),
                             triangle_indices=np.arange(3 * len(tri)).reshape(-1, 3),
                             vertex_normals=np.repeat(normals, 3, axis=0), albedo_factor=(176, 184, 196, 255)),
                   static=True, recording=rec)
        radius = 0.012 * half
        for i, (name, r) in enumerate(vessel.points.items()):
            r = np.asarray(r, dtype=float)
            self.point_offsets[name] = R0 @ (r - cog)
            color = _PALETTE[i % len(_PALETTE)]
            rr.log(f"/world/vessel/body/points/{_part(name)}",
                   rr.Points3D([r], radii=radius, colors=[color], labels=[name], show_labels=True),
                   static=True, recording=rec)
            rr.log(f"/world/vessel/acc/{_part(name)}",
                   rr.Arrows3D.from_fields(origins=[self.point_offsets[name]], colors=[color], radii=0.4 * radius),
                   static=True, recording=rec)

    def log_info(self, text: str) -> None:
        """Static markdown shown in the "Vessel and trial" tab."""
        rr.log("/info", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True, recording=self.rec)

    # ------------------------------------------------------------------------------ time series
    def log_pose(self, t_s, pose6) -> None:
        """Transform of the vessel frame: CoG at (x, y, z_G + z), orientation R = Rz(yaw) Ry(pitch) Rx(roll).

        Parameters
        ----------
        t_s : float or array (n,)
            Sample time(s) (s on the ``sim_time`` timeline).
        pose6 : array (6,) or (n, 6)
            CoG displacement x, y, z (m) and roll, pitch, yaw (rad), as /vessel/pose.
        """
        from vtwin_recording.recording import quaternion_from_rpy

        t = _times(t_s)
        p = np.asarray(pose6, dtype=float).reshape(len(t), 6)
        trans = p[:, :3] + np.array([0.0, 0.0, self.z_cog])
        quat = quaternion_from_rpy(p[:, 3], p[:, 4], p[:, 5])
        bad = ~np.all(np.isfinite(np.hstack([trans, quat])), axis=1)
        if bad.any():  # a NaN transform breaks the whole scene: drop such samples
            t, trans, quat = t[~bad], trans[~bad], quat[~bad]
            if not len(t):
                return
        if len(t) == 1:
            rr.set_time(TIMELINE, duration=float(t[0]), recording=self.rec)
            rr.log("/world/vessel", rr.Transform3D(translation=trans[0], quaternion=quat[0]), recording=self.rec)
        else:
            rr.send_columns("/world/vessel", indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                            columns=rr.Transform3D.columns(translation=trans, quaternion=quat), recording=self.rec)

    def log_motions(self, t_s, pose6) -> None:
        """Time series of the rigid-body motions: surge, sway, heave (m); roll, pitch, yaw (deg)."""
        t = _times(t_s)
        p = np.asarray(pose6, dtype=float).reshape(len(t), 6)
        for j, (key, label) in enumerate((("surge_m", "surge (m)"), ("sway_m", "sway (m)"), ("heave_m", "heave (m)"),
                                          ("roll_deg", "roll (deg)"), ("pitch_deg", "pitch (deg)"),
                                          ("yaw_deg", "yaw (deg)"))):
            v = p[:, j] if j < 3 else np.rad2deg(p[:, j])
            self._scalars(f"/motions/{key}", t, v, label, _PALETTE[j])

    def log_imu(self, point: str, t_s, f, w=None, g: float | None = None) -> None:
        """Acceleration arrow and acc x/y/z time series of one point.

        Parameters
        ----------
        point : str
            Point name (as in the vessel file and the topic /vessel/points/<point>/imu).
        t_s : float or array (n,)
            Sample time(s) (s).
        f : array (3,) or (n, 3)
            Specific force in body axes (m/s^2, gravity included, REP 145); NaN axes are not measured.
        w : array (3,) or (n, 3), optional
            Body rates (rad/s): accepted for the shape of the IMU message, not drawn (the pose shows
            the rotation).
        g : float, optional
            Gravity (m/s^2) removed from f: ``acc_ship = f - (0, 0, g)``; default the vessel's.
        """
        t = _times(t_s)
        acc = np.asarray(f, dtype=float).reshape(len(t), 3) - np.array([0.0, 0.0, self._g(g)])
        base = f"/acceleration/{_part(point)}"
        for j, ax in enumerate("xyz"):
            self._scalars(f"{base}/{ax}", t, acc[:, j], f"{point} acc_{ax} (m/s²)", _AXIS_COLORS[ax])
        if point not in self.point_offsets:  # no description yet: no origin to draw an arrow from
            return
        vec = np.nan_to_num(acc, nan=0.0) * self._scale()
        path = f"/world/vessel/acc/{_part(point)}"
        if len(t) == 1:
            rr.set_time(TIMELINE, duration=float(t[0]), recording=self.rec)
            rr.log(path, rr.Arrows3D.from_fields(vectors=vec), recording=self.rec)
        else:
            rr.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                            columns=rr.Arrows3D.columns(vectors=vec), recording=self.rec)

    def log_relative(self, point: str, t_s, rel) -> None:
        """Relative wave elevation time series of one watch point (``/relative_elevation/<point>``).

        Parameters
        ----------
        point : str
            Watch point name (topic /vessel/watch/<point>/relative_elevation).
        t_s : float or array (n,)
            Sample time(s) (s).
        rel : float or array (n,)
            Relative wave elevation (m, positive: water towards the point).
        """
        t = _times(t_s)
        self._scalars(f"/relative_elevation/{_part(point)}", t, np.asarray(rel, dtype=float).reshape(len(t)),
                      f"{point} relative elevation (m)")

    def log_diagnostics(self, t_s: float, statuses) -> None:
        """Utilisation and MSI of one /diagnostics message (see :meth:`log_diagnostics_series`)."""
        self.log_diagnostics_series([t_s], [statuses])

    def log_diagnostics_series(self, times_s, status_lists) -> None:
        """Utilisation (value / limit) per mode/criterion/location and MSI series of /diagnostics messages.

        Parameters
        ----------
        times_s : sequence of float
            Time of each message (s).
        status_lists : sequence of sequences of DiagnosticStatus
            Statuses named ``motion_monitor/<mode>/<criterion>/<location>`` (rclpy or rosbags messages,
            or dicts with name, level, message, values {key: value}); others are ignored here except for
            level changes, which go to the /diagnostics/log text log.
        """
        util: dict[str, tuple[list, list, str, tuple]] = {}
        msi: dict[str, tuple[list, list, str, tuple]] = {}
        for t, statuses in zip(times_s, status_lists):
            for s in statuses:
                name, level, message, values = _status_fields(s)
                if self._levels.get(name) != level:
                    if name in self._levels or level != 0:
                        rr.set_time(TIMELINE, duration=float(t), recording=self.rec)
                        rr.log("/diagnostics/log",
                               rr.TextLog(f"{name}: {LEVEL_NAMES.get(level, level)} {message}".strip(),
                                          level=_RR_LEVEL.get(level, "INFO")), recording=self.rec)
                    self._levels[name] = level
                parts = name.split("/")
                if len(parts) != 4 or parts[0] != "motion_monitor":
                    continue
                _, mode, crit, loc = parts
                key = "/".join(_part(p) for p in (mode, crit, loc))
                color = self._mode_color(mode)
                u = _float(values.get("utilisation"))
                if u is not None:
                    d = util.setdefault(key, ([], [], f"{mode}: {crit} @ {loc}", color))
                    d[0].append(t)
                    d[1].append(u)
                if values.get("statistic") in MSI_STATISTICS:
                    v = _float(values.get("value"))
                    if v is not None:
                        d = msi.setdefault(key, ([], [], f"{mode}: {crit} @ {loc} (%)", color))
                        d[0].append(t)
                        d[1].append(v)
        for root, series in (("/diagnostics/utilisation", util), ("/diagnostics/msi", msi)):
            for key, (ts, vs, label, color) in series.items():
                self._scalars(f"{root}/{key}", np.asarray(ts, float), vs, label, color)

    def _log_polar_grid(self) -> None:
        if self._polar_grid:
            return
        self._polar_grid = True
        circle = np.arange(0.0, 361.0, 5.0)
        rings = [polar_xy(circle, r) for r in POLAR_RINGS]
        colors = [(200, 40, 40) if r == 1.0 else (150, 150, 150) for r in POLAR_RINGS]
        radii = [0.02 if r == 1.0 else 0.006 for r in POLAR_RINGS]
        rr.log("/operability/polar/grid/rings", rr.LineStrips2D(rings, colors=colors, radii=radii, draw_order=1.0),
               static=True, recording=self.rec)
        spokes_deg = np.arange(0.0, 360.0, 45.0)
        spokes = [polar_xy([h, h], [0.0, POLAR_RINGS[-1]]) for h in spokes_deg]
        rr.log("/operability/polar/grid/spokes", rr.LineStrips2D(spokes, colors=[(150, 150, 150)], radii=0.004,
                                                                 draw_order=1.0), static=True, recording=self.rec)
        names = {0.0: "0 following", 90.0: "90 beam (from stbd)", 180.0: "180 head", 270.0: "270 beam (from port)"}
        labels = [names.get(h, f"{h:.0f}") for h in spokes_deg]
        rr.log("/operability/polar/grid/labels",
               rr.Points2D(polar_xy(spokes_deg, 2.12), radii=0.01, colors=[(120, 120, 120)], labels=labels,
                           show_labels=True), static=True, recording=self.rec)
        rr.log("/operability/polar/grid/limit",
               rr.Points2D(polar_xy([135.0], [1.0]), radii=0.001, colors=[(200, 40, 40)],
                           labels=["utilisation 1.0 = limit"], show_labels=True), static=True, recording=self.rec)
        rr.log("/operability/polar/grid/bow",
               rr.Points2D([[0.0, -POLAR_BOUND + 0.05]], radii=0.001, labels=["bow ↑ (drawn where the waves come from)"],
                           show_labels=True), static=True, recording=self.rec)

    def log_operability(self, t_s: float, data) -> None:
        """The operability polar and the go/no-go summary of one /operability message.

        Parameters
        ----------
        t_s : float
            Message time (s).
        data : dict or str
            The ``operability/1`` JSON (dict or text): per mode the predicted utilisation vs heading,
            go, level, governing criterion, time to limit.
        """
        if isinstance(data, (str, bytes)):
            data = json.loads(data)
        self._log_polar_grid()
        rr.set_time(TIMELINE, duration=float(t_s), recording=self.rec)
        modes = data.get("modes") or {}
        sea = data.get("sea_state") or {}
        lines = [f"**Sea state** Hs {sea.get('hs_m', '?')} m, Tp {sea.get('tp_s', '?')} s, heading "
                 f"{sea.get('heading_deg', '?')} deg ({sea.get('source', '?')})"
                 + ("  — *warming up*" if data.get("warming_up") else ""), "",
                 "| mode | go | level | utilisation | governing | best heading | time to limit |",
                 "|---|---|---|---|---|---|---|"]
        for mode, m in modes.items():
            color = self._mode_color(mode)
            pred = m.get("predicted") or {}
            polar = pred.get("polar") or {}
            h = np.asarray(polar.get("headings_deg") or [], dtype=float)
            u = np.asarray([np.nan if x is None else x for x in (polar.get("utilisation") or [])], dtype=float)
            path = f"/operability/polar/modes/{_part(mode)}"
            if len(h) and len(h) == len(u):
                ok = np.isfinite(u)
                hh, uu = h[ok], u[ok]
                if len(hh):
                    closed = len(hh) > 2 and (hh[-1] - hh[0]) % 360.0 > 180.0  # a full circle of headings
                    xy = polar_xy(np.r_[hh, hh[:1]] if closed else hh, np.r_[uu, uu[:1]] if closed else uu)
                    rr.log(path, rr.LineStrips2D([xy], colors=[color], radii=0.012, labels=[mode], draw_order=5.0),
                           recording=self.rec)
            cur = pred.get("current_heading_deg")
            uc = pred.get("utilisation_at_current")
            if cur is not None and uc is not None:
                rr.log(f"{path}/current", rr.Points2D(polar_xy([cur], [uc]), radii=0.05, colors=[color],
                                                      draw_order=6.0), recording=self.rec)
            go = m.get("go")
            gov = m.get("governing") or {}
            util = m.get("utilisation")
            ttl = m.get("time_to_limit_s")
            lines.append("| {} | {} | {} | {} | {} | {} | {} |".format(
                mode, {True: "GO", False: "**NO-GO**"}.get(go, "–"), m.get("level", "–"),
                "–" if util is None else f"{util:.2f}",
                f"{gov.get('criterion', '–')} @ {gov.get('location', '–')}" if gov else "–",
                "–" if pred.get("best_heading_deg") is None else
                f"{pred['best_heading_deg']:.0f} deg (u {pred.get('utilisation_at_best', float('nan')):.2f})",
                "–" if ttl is None else f"{ttl / 60.0:.0f} min"))
        rr.log("/operability/summary", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
               recording=self.rec)


# ---------------------------------------------------------------------------------------------
# recording -> .rrd


def downsample_stride(t_s, max_rate_hz: float) -> int:
    """Keep every k-th sample so that the rate stays at or below ``max_rate_hz`` (k >= 1).

    The rate is 1 / median step of ``t_s``; k = ceil(rate / max_rate_hz).
    """
    t = np.asarray(t_s, dtype=float)
    if max_rate_hz is None or max_rate_hz <= 0 or len(t) < 2:
        return 1
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        return 1
    return max(1, math.ceil((1.0 / dt) / max_rate_hz - 1e-9))


@dataclass
class ToRerunResult:
    """What :func:`to_rerun` wrote."""

    path: Path
    pose_samples: int  # rows of the /world/vessel transform (after downsampling)
    pose_stride: int  # every k-th pose sample kept
    t_start_s: float | None  # first and last pose time written (s, sim_time)
    t_end_s: float | None
    points: list[str] = field(default_factory=list)
    watch_points: list[str] = field(default_factory=list)  # relative wave elevation series written
    diagnostics_messages: int = 0
    diagnostics_source: str = "none"  # "recording" | "computed" | "none"
    operability_messages: int = 0
    notes: list[str] = field(default_factory=list)
    wall_s: float = 0.0


def _read_monitor_topics(path: Path, start_time_ns: int):
    """(diagnostics [(t_s, statuses)], operability [(t_s, dict)]) of a recording, decoded with rosbags."""
    from vtwin_recording.recording import open_reader, typestore

    _, reader = open_reader(path)
    ts = typestore()
    diags, ops = [], []
    try:
        conns = [c for c in reader.connections if c.topic in (T.DIAGNOSTICS, T.OPERABILITY)]
        if not conns:
            return diags, ops
        for conn, log_ns, data in reader.messages(connections=conns):
            msg = ts.deserialize_cdr(data, conn.msgtype)
            if conn.topic == T.DIAGNOSTICS:
                st = msg.header.stamp
                ns = st.sec * 1_000_000_000 + st.nanosec or log_ns
                diags.append(((ns - start_time_ns) * 1e-9, list(msg.status)))
            else:
                try:
                    d = json.loads(msg.data)
                except ValueError:
                    LOG.warning("%s: an /operability message is not JSON; skipped", path)
                    continue
                ns = int(d.get("stamp_ns") or log_ns)
                ops.append(((ns - start_time_ns) * 1e-9, d))
    finally:
        reader.close()
    return diags, ops


def _report_statuses(report, vessel_name: str) -> list[dict]:
    """DiagnosticStatus-like dicts of a ``vtwin.ops.monitor.MonitorReport``, named as the monitor node names them."""
    out = []
    for r in report.results:
        crit = r.criterion
        out.append({"name": f"motion_monitor/{r.name}", "hardware_id": vessel_name,
                    "level": {"OK": 0, "WARN": 1, "ERROR": 2}.get(r.level, 3), "message": r.detail,
                    "values": {"utilisation": "nan" if r.utilisation is None else repr(float(r.utilisation)),
                               "value": "nan" if r.value is None else repr(float(r.value)),
                               "limit": repr(float(r.limit)), "statistic": crit.statistic, "channel": crit.channel}})
    return out


def _offline_diagnostics(rec, vessel, notes: list[str], every_s: float) -> list:
    """Diagnostics computed from the recording by ``vtwin.ops.monitor.monitor_recording`` (if it exists)."""
    try:
        from vtwin.ops.criteria import load_criteria
        from vtwin.ops.monitor import monitor_recording
    except ImportError as exc:
        notes.append(f"the recording has no /diagnostics and the offline monitor is not available ({exc}): "
                     "no utilisation/MSI panels")
        LOG.info(notes[-1])
        return []
    if vessel is None:
        notes.append("the recording has no usable /vessel/description: no offline monitor")
        return []
    try:
        reports = monitor_recording(rec, load_criteria(), every_s=every_s, vessel=vessel)
    except (TypeError, ValueError, VtwinError) as exc:  # TypeError: the monitor's API changed under us
        notes.append(f"offline monitor failed ({type(exc).__name__}: {exc}): no utilisation/MSI panels")
        LOG.warning(notes[-1])
        return []
    notes.append(f"/diagnostics computed offline (vtwin.ops.monitor, default criteria, every {every_s:g} s)")
    return [(float(r.t_s), _report_statuses(r, vessel.name)) for r in reports]


def _info_markdown(rec, path: Path, vessel) -> str:
    trial = rec.trial
    keys = ("kind", "hs_m", "tp_s", "gamma", "heading_deg", "heading_convention", "amplitude_m", "period_s", "seed",
            "source")
    rows = [f"| {k} | {trial[k]} |" for k in keys if k in trial]
    head = f"## {vessel.name}\n\n{vessel.description}\n\n" if vessel is not None else "## (no vessel description)\n\n"
    return (head + f"Recording `{path}`\n\n| trial | |\n|---|---|\n" + "\n".join(rows)
            + "\n\nTimeline `sim_time`: header stamp minus the recording's start (s).")


def to_rerun(recording_dir, out_rrd, *, max_rate_hz: float = 20.0, application_id: str = "vtwin",
             mesh_panel_size_m: float | None = None, monitor: bool = True, monitor_every_s: float = 1.0
             ) -> ToRerunResult:
    """Convert a ``recording/1`` recording into a Rerun ``.rrd`` file (with the blueprint).

    Parameters
    ----------
    recording_dir : str or Path
        rosbag2 directory (or bare .mcap) of the recording.
    out_rrd : str or Path
        File to write (overwritten).
    max_rate_hz : float, optional
        Pose and IMU series denser than this are decimated (every k-th sample, :func:`downsample_stride`);
        /diagnostics and /operability are kept whole.
    application_id : str, optional
        Rerun application id.
    mesh_panel_size_m : float, optional
        Panel size of the drawn hull (m); default the vessel file's.
    monitor : bool, optional
        Compute /diagnostics offline when the recording has none (below); False skips it.
    monitor_every_s : float, optional
        Evaluation interval of that offline monitor (s).

    Returns
    -------
    ToRerunResult

    Notes
    -----
    If the recording has no /diagnostics, they are computed offline with
    ``vtwin.ops.monitor.monitor_recording`` (default criteria file) when that module imports; otherwise,
    or if it fails, a note in ``ToRerunResult.notes`` (and the log) says why the panels are empty.
    """
    from vtwin_recording.recording import read_recording

    wall0 = time.perf_counter()
    path = Path(recording_dir)
    out = Path(out_rrd)
    rec = read_recording(path)
    notes: list[str] = []
    vessel = None
    if rec.vessel_yaml:
        try:
            vessel = vessel_from_text(rec.vessel_yaml)
        except VtwinError as exc:
            notes.append(f"vessel description not usable ({exc}): no hull or point markers")
    else:
        notes.append("the recording has no /vessel/description: no hull or point markers")

    out.parent.mkdir(parents=True, exist_ok=True)
    stream = rr.RecordingStream(application_id, recording_id=str(uuid.uuid4()))
    stream.save(out, default_blueprint=blueprint())
    logger = RerunLogger(stream)
    if vessel is not None:
        mesh = None
        try:
            from vtwin.hydro.hull import hull_mesh

            mesh = hull_mesh(vessel, panel_size=mesh_panel_size_m)
        except VtwinError as exc:
            notes.append(f"hull mesh not available ({exc}); drawing points only")
            mesh = False
        logger.log_vessel(vessel, mesh)
    logger.log_info(_info_markdown(rec, path, vessel))

    res = ToRerunResult(path=out, pose_samples=0, pose_stride=1, t_start_s=None, t_end_s=None, notes=notes)
    if rec.pose is not None and len(rec.pose[0]):
        t, pose = rec.pose
        k = downsample_stride(t, max_rate_hz)
        t, pose = t[::k], pose[::k]
        logger.log_pose(t, pose)
        logger.log_motions(t, pose)
        res.pose_samples, res.pose_stride = len(t), k
        res.t_start_s, res.t_end_s = float(t[0]), float(t[-1])
    for name, (t, f, w) in rec.imu.items():
        if not len(t):
            continue
        k = downsample_stride(t, max_rate_hz)
        logger.log_imu(name, t[::k], f[::k], w[::k])
        res.points.append(name)
    for name, (t, r) in rec.relative.items():
        if not len(t):
            continue
        k = downsample_stride(t, max_rate_hz)
        logger.log_relative(name, t[::k], r[::k])
        res.watch_points.append(name)

    diags, ops = _read_monitor_topics(path, rec.start_time_ns)
    if diags:
        res.diagnostics_source = "recording"
    elif monitor:
        diags = _offline_diagnostics(rec, vessel, notes, monitor_every_s)
        res.diagnostics_source = "computed" if diags else "none"
    if diags:
        logger.log_diagnostics_series([d[0] for d in diags], [d[1] for d in diags])
    for t, d in ops:
        logger.log_operability(t, d)
    res.diagnostics_messages, res.operability_messages = len(diags), len(ops)
    stream.flush()
    stream.disconnect()
    res.wall_s = time.perf_counter() - wall0
    return res


# ---------------------------------------------------------------------------------------------
# web viewer


def _free_port(bind: str) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((bind, 0))
        return s.getsockname()[1]


def _listening(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.2):
            return True
    except OSError:
        return False


def _rerun_cli() -> list[str]:
    """The rerun CLI of this environment (the python wrapper that execs the native viewer)."""
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    return [exe] if exe else [sys.executable, "-m", "rerun_cli"]


@dataclass
class WebViewer:
    """A served Rerun web viewer (see :func:`serve_web`); ``stop()`` ends its process group."""

    url: str
    bind: str
    web_port: int
    grpc_port: int
    process: subprocess.Popen
    log_path: Path | None = None

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{self.bind}:{self.grpc_port}/proxy"

    def stop(self, timeout_s: float = 5.0) -> None:
        """Terminate the python wrapper and the native viewer (its whole process group); idempotent."""
        p = self.process
        if p.poll() is not None and not _group_alive(p.pid):
            return
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                break
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                if p.poll() is not None and not _group_alive(p.pid):
                    return
                time.sleep(0.05)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _launch(extra_args: list[str], *, bind: str, web_port: int | None, grpc_port: int, timeout_s: float,
            log_path) -> WebViewer:
    """Start the rerun CLI in its own process group and wait until its ports listen."""
    cli = _rerun_cli()
    subprocess.run([*cli, "analytics", "disable"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=60, check=False)
    cmd = [*cli, "--bind", bind, "--port", str(grpc_port), *extra_args]
    out = open(log_path, "ab") if log_path else subprocess.DEVNULL
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
    finally:
        if log_path:
            out.close()
    from urllib.parse import quote

    grpc_url = f"rerun+http://{bind}:{grpc_port}/proxy"
    url = f"http://{bind}:{web_port}/?url={quote(grpc_url, safe='')}" if web_port else grpc_url
    viewer = WebViewer(url=url, bind=bind, web_port=web_port or 0, grpc_port=grpc_port, process=proc,
                       log_path=Path(log_path) if log_path else None)
    ports = [p for p in (web_port, grpc_port) if p]
    deadline = time.monotonic() + timeout_s
    while not all(_listening(bind, p) for p in ports):
        if proc.poll() is not None or time.monotonic() > deadline:
            viewer.stop()
            why = (f"exited with code {proc.returncode}" if proc.poll() is not None
                   else f"is not listening after {timeout_s:g} s")
            raise ViewerError(f"rerun viewer ({' '.join(cmd)}) {why}; are ports {ports} free"
                              + (" and is there a display?" if not web_port else "?"))
        time.sleep(0.1)
    return viewer


def serve_web(rrd_or_stream, *, bind: str = "127.0.0.1", web_port: int | None = None, grpc_port: int | None = None,
              timeout_s: float = 30.0, log_path=None) -> WebViewer:
    """Serve an ``.rrd`` file or a live recording stream in the Rerun web viewer.

    Runs ``rerun --serve-web --bind <bind>`` in its own process group (analytics disabled first).

    Parameters
    ----------
    rrd_or_stream : str, Path or rerun.RecordingStream
        File to serve, or a stream that is then connected to the viewer's gRPC proxy (with the blueprint).
    bind : str, optional
        Address both servers listen on: 127.0.0.1 unless told otherwise (never 0.0.0.0 by default,
        which is rerun's own default).
    web_port, grpc_port : int, optional
        HTTP port of the web viewer and gRPC port of the data proxy; default free ports.
    timeout_s : float, optional
        How long to wait for both ports to listen (s).
    log_path : str or Path, optional
        File for the viewer's output (default discarded).

    Returns
    -------
    WebViewer
        ``.url`` to open in a browser, ``.stop()``.

    Raises
    ------
    ViewerError
        The file does not exist, or the viewer did not start listening in time.
    """
    stream = rrd_or_stream if isinstance(rrd_or_stream, rr.RecordingStream) else None
    args = ["--serve-web", "--web-viewer-port", str(int(web_port or _free_port(bind)))]
    if stream is None:
        rrd = Path(rrd_or_stream)
        if not rrd.is_file():
            raise ViewerError(f"{rrd}: no such .rrd file to serve (make one with `vtwin to-rerun DIR -o FILE.rrd`)")
        args.append(str(rrd))
    viewer = _launch(args, bind=bind, web_port=int(args[2]), grpc_port=int(grpc_port or _free_port(bind)),
                     timeout_s=timeout_s, log_path=log_path)
    if stream is not None:
        stream.connect_grpc(viewer.grpc_url, default_blueprint=blueprint())
    return viewer


def spawn_viewer(stream: rr.RecordingStream, *, bind: str = "127.0.0.1", grpc_port: int | None = None,
                 timeout_s: float = 30.0, log_path=None) -> WebViewer:
    """Start the native Rerun viewer (needs a display) with its gRPC server on ``bind`` and connect ``stream``.

    Unlike ``rr.spawn``, the viewer's server listens on 127.0.0.1 (by default) and is stopped by ``.stop()``.
    """
    viewer = _launch([], bind=bind, web_port=None, grpc_port=int(grpc_port or _free_port(bind)), timeout_s=timeout_s,
                     log_path=log_path)
    stream.connect_grpc(viewer.grpc_url, default_blueprint=blueprint())
    return viewer
