"""trigrid robot: the pure search core (no ROS) and the thin rclpy node around it."""
