"""Keeping and watching a flight: the rosbag2 buffer and the Foxglove live view."""
