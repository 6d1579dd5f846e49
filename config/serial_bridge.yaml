# Parameters of /serial_bridge (quad_serial_bridge/bridge_node.py declares them with ranges).
serial_bridge:
  ros__parameters:
    port: /dev/ttyACM0          # the Uno; virtual_arduino --link /tmp/quad_stand for the sim
    baud: 115200                # [bit/s], as the firmware
    telemetry_timeout_s: 0.1    # [s] telemetry older than this is stale: disarm, refuse arming
    command_timeout_s: 0.1      # [s] /esc_command older than this: stop pulse, disarm
    reconnect_period_s: 0.5     # [s] retry period while the port is missing
    arm_timeout_s: 0.5          # [s] ~/arm waits this long for the firmware to confirm
    esc_min_us: 1000.0          # [us] pulse width limits of what is sent
    esc_max_us: 2000.0
    esc_stop_us: 1000.0         # [us] the stop pulse
    arm_max_tilt_rad: 0.5236    # [rad] arming needs |roll| and |pitch| below this (30 deg)
