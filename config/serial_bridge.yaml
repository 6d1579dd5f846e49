# Parameters of /serial_bridge (quad_serial_bridge/bridge_node.py declares them with ranges).
# `ros2 param set /serial_bridge NAME VALUE` applies at once (the next frame obeys new limits);
# refused with the reason: out of range, esc_min_us >= esc_max_us, esc_stop_us > esc_min_us,
# port and baud (read at start). docs/serial_protocol.md, "Bridge".
serial_bridge:
  ros__parameters:
    port: /dev/ttyACM0          # the Uno; virtual_arduino --link /tmp/quad_stand for the sim
    baud: 115200                # [bit/s], as the firmware
    telemetry_timeout_s: 0.1    # [s] 0.05-2: stop pulse at most this long after the last telemetry
    command_timeout_s: 0.1      # [s] 0.05-2: stop pulse at most this long after the last command
    reconnect_period_s: 0.5     # [s] retry period while the port is missing
    arm_timeout_s: 0.5          # [s] ~/arm waits this long for the firmware to confirm
    esc_min_us: 1000.0          # [us] pulse width limits of what is sent: 1000-2000, what
    esc_max_us: 2000.0          #      the board can output
    esc_stop_us: 1000.0         # [us] the stop pulse: 1000-1100 (firmware arming), <= esc_min_us
    arm_max_tilt_rad: 0.5236    # [rad] arming needs |roll| and |pitch| below this (30 deg)
    battery_land_grace_s: 5.0   # [s] 0-60: armed below battery_min_v, land after this long
