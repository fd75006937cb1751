"""ROS 2 adapter of the motion monitor (rclpy lives here, never in ``vtwin``).

``monitor_node``: rolling-window seakeeping criteria (``vtwin.ops.criteria``, ``vtwin.ops.monitor``) and
operability advice (``vtwin.ops.operability``) published on /diagnostics and /operability.
"""
