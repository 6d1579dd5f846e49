"""Launch the simulated graph on a ROS 2 install: plant_sim, attitude_controller, player."""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description():
    """Return the graph: mode, variant, scenario and plant_file are launch arguments."""
    share = get_package_share_directory('quad_plant_sim')
    default_plant = os.path.join(share, '..', '..', '..', '..', 'config', 'plant_sim.yaml')
    mode = LaunchConfiguration('mode')
    sim_time = PythonExpression(["'", mode, "' == 'lockstep'"])
    # As sim_graph: in lockstep (up to ~100x real time) 10 s of simulated hover before the
    # scenario, so the player's schedule reaches the controller first.
    start_delay = PythonExpression(["10.0 if '", mode, "' == 'lockstep' else 1.0"])
    return LaunchDescription([
        DeclareLaunchArgument('mode', default_value='realtime'),
        DeclareLaunchArgument('variant', default_value='adaptive_it2_nl_fopid'),
        DeclareLaunchArgument('scenario', default_value='pulse'),
        DeclareLaunchArgument('plant_file', default_value=default_plant),
        DeclareLaunchArgument('play', default_value='true'),
        Node(package='quad_plant_sim', executable='plant_sim', name='plant_sim',
             parameters=[LaunchConfiguration('plant_file'), {'mode': mode}]),
        Node(package='quad_attitude_control', executable='controller',
             name='attitude_controller',
             parameters=[{'variant': LaunchConfiguration('variant'),
                          'use_sim_time': sim_time}]),
        Node(package='quad_scenarios', executable='setpoint_player', name='setpoint_player',
             condition=IfCondition(LaunchConfiguration('play')),
             parameters=[{'scenario': LaunchConfiguration('scenario'),
                          'use_sim_time': sim_time, 'start_delay_s': start_delay}]),
    ])
