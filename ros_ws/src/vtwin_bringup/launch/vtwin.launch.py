"""Simulator + motion monitor + recorder for a full ROS 2 install (``ros2 launch vtwin_bringup vtwin.launch.py``).

The same processes ``vtwin up`` starts on the PyPI wheels, which have no ``ros2 launch``. Keep the
loopback-only Fast DDS profile (``FASTRTPS_DEFAULT_PROFILES_FILE``, set by scripts/env.sh) unless the
ship's network is meant.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory("vessel_sim")
    cfg = os.path.join(share, "config")
    arg = LaunchConfiguration
    return LaunchDescription([
        DeclareLaunchArgument("vessel", default_value="wtiv"),
        DeclareLaunchArgument("hs_m", default_value="1.8"),
        DeclareLaunchArgument("tp_s", default_value="8.2"),
        DeclareLaunchArgument("heading_deg", default_value="135.0"),
        DeclareLaunchArgument("real_time_factor", default_value="1.0"),
        DeclareLaunchArgument("record", default_value="true"),
        DeclareLaunchArgument("output", default_value="bags/recording"),
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", "SYSTEM_DEFAULT"),
        SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", os.path.join(cfg, "fastdds_localhost.xml")),
        Node(package="vessel_sim", executable="recorder", name="vtwin_recorder", condition=IfCondition(arg("record")),
             parameters=[{"output": arg("output"), "use_sim_time": True}]),
        Node(package="motion_monitor", executable="motion_monitor", name="motion_monitor",
             parameters=[os.path.join(cfg, "motion_monitor.yaml"), {"use_sim_time": True}]),
        Node(package="vessel_sim", executable="vessel_sim", name="vessel_sim",
             parameters=[os.path.join(cfg, "vessel_sim.yaml"),
                         {"vessel": arg("vessel"), "hs_m": arg("hs_m"), "tp_s": arg("tp_s"),
                          "heading_deg": arg("heading_deg"), "real_time_factor": arg("real_time_factor"),
                          "wait_for_subscribers": 1}]),
    ])
