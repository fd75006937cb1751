"""The ROS 2 nodes of the twin: simulator, recorder and replay, and their rclpy plumbing (``ros_common``).

rclpy lives here and in ``motion_monitor`` and ``vtwin_viewer``, never in ``vtwin`` or ``vtwin_recording``.
``config/`` holds the loopback-only Fast DDS profile and the nodes' default parameters.
"""
