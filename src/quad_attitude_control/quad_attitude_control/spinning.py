"""
How the project's nodes spin: rclpy's EventsExecutor, driven by `spin_once` in a loop.

rclpy's EventsExecutor (C++) costs about a third of the CPU per lockstep step of the Python
SingleThreadedExecutor, which rebuilds its wait set on every `spin_once`. Its `spin()` stops
firing timers and ignores SIGINT in the Jazzy wheels here, so `spin_until_shutdown` calls
`spin_once` in a loop. QUAD_EXECUTOR=single (or the older QUAD_PLANT_EXECUTOR=single) selects
the SingleThreadedExecutor, for comparison.
"""
import os

import rclpy
from rclpy.executors import ExternalShutdownException


def make_executor():
    """Return the executor the nodes use (EventsExecutor unless QUAD_EXECUTOR=single)."""
    choice = os.environ.get('QUAD_EXECUTOR', os.environ.get('QUAD_PLANT_EXECUTOR', 'events'))
    if choice == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def spin_until_shutdown(node):
    """Spin `node` until Ctrl-C or shutdown, then destroy it and shut rclpy down."""
    executor = make_executor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
