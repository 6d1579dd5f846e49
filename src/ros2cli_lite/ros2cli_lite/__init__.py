"""A ros2 command on plain rclpy for machines without ros2cli."""
