"""Write a recording in the recording/1 layout (docs/ros.md) with rosbags directly (no vessel_sim code)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_JAZZY)
_M = TS.types


def _stamp(t):
    ns = int(round(t * 1e9))
    return _M["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9), ns


def _header(t, frame):
    st, ns = _stamp(t)
    return _M["std_msgs/msg/Header"](stamp=st, frame_id=frame), ns


def write(path: Path, *, vessel_yaml: str, trial: dict, pose=None, imu=None, probes=None):
    """pose: (t (n,), xyz (n, 3), rpy (n, 3)); imu: name -> (t, f (n, 3), w (n, 3)); probes: name -> (t, xy, eta)."""
    path = Path(path)
    S = _M["std_msgs/msg/String"]
    msgs = []  # (ns, connection key, message)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        cons = {}

        def con(topic, typ):
            if topic not in cons:
                cons[topic] = w.add_connection(topic, typ, typestore=TS)
            return cons[topic]

        c_d = con("/vessel/description", "std_msgs/msg/String")
        c_t = con("/trial", "std_msgs/msg/String")
        t0 = min(x[0][0] for x in [pose, *(imu or {}).values(), *(probes or {}).values()] if x is not None)
        ns0 = int(round(t0 * 1e9))
        w.write(c_d, ns0, TS.serialize_cdr(S(data=vessel_yaml), "std_msgs/msg/String"))
        w.write(c_t, ns0, TS.serialize_cdr(S(data=json.dumps(trial)), "std_msgs/msg/String"))
        if pose is not None:
            c = con("/vessel/pose", "geometry_msgs/msg/PoseStamped")
            t, xyz, rpy = pose
            for i in range(t.size):
                h, ns = _header(t[i], "world")
                r, p, y = rpy[i]
                cr, sr, cp, sp, cy, sy = (math.cos(r / 2), math.sin(r / 2), math.cos(p / 2), math.sin(p / 2),
                                          math.cos(y / 2), math.sin(y / 2))
                q = _M["geometry_msgs/msg/Quaternion"](x=sr * cp * cy - cr * sp * sy, y=cr * sp * cy + sr * cp * sy,
                                                       z=cr * cp * sy - sr * sp * cy, w=cr * cp * cy + sr * sp * sy)
                m = _M["geometry_msgs/msg/PoseStamped"](header=h, pose=_M["geometry_msgs/msg/Pose"](
                    position=_M["geometry_msgs/msg/Point"](x=float(xyz[i, 0]), y=float(xyz[i, 1]), z=float(xyz[i, 2])),
                    orientation=q))
                msgs.append((ns, c, TS.serialize_cdr(m, "geometry_msgs/msg/PoseStamped")))
        for name, (t, f, wr) in (imu or {}).items():
            c = con(f"/vessel/points/{name}/imu", "sensor_msgs/msg/Imu")
            V3 = _M["geometry_msgs/msg/Vector3"]
            unknown = np.zeros(9)
            unknown[0] = -1.0
            for i in range(t.size):
                h, ns = _header(t[i], name)
                m = _M["sensor_msgs/msg/Imu"](
                    header=h, orientation=_M["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                    orientation_covariance=unknown, angular_velocity=V3(x=float(wr[i, 0]), y=float(wr[i, 1]), z=float(wr[i, 2])),
                    angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=V3(x=float(f[i, 0]), y=float(f[i, 1]), z=float(f[i, 2])),
                    linear_acceleration_covariance=np.zeros(9))
                msgs.append((ns, c, TS.serialize_cdr(m, "sensor_msgs/msg/Imu")))
        for name, (t, xy, eta) in (probes or {}).items():
            c = con(f"/waves/{name}/elevation", "geometry_msgs/msg/PointStamped")
            for i in range(t.size):
                h, ns = _header(t[i], "world")
                m = _M["geometry_msgs/msg/PointStamped"](header=h, point=_M["geometry_msgs/msg/Point"](
                    x=float(xy[0]), y=float(xy[1]), z=float(eta[i])))
                msgs.append((ns, c, TS.serialize_cdr(m, "geometry_msgs/msg/PointStamped")))
        msgs.sort(key=lambda m: m[0])
        for ns, c, data in msgs:
            w.write(c, ns, data)
