"""Scenarios, the attitude metrics and the setpoint_player node (what the graph flies)."""
