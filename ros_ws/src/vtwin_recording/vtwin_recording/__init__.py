"""The recording/1 format of the vessel motion digital twin: topic schema, codec, rosbag2 MCAP files (crash-safe writer, check and repair), twin and campaign recordings. No rclpy."""
