"""Start sim_node (and optionally param_node with a schedule) on a full ROS 2 Jazzy install.

    ros2 launch rail_mem_sim rail_mem_sim.launch.py
    ros2 launch rail_mem_sim rail_mem_sim.launch.py schedule:=table5 real_time_factor:=0.0
    ros2 launch rail_mem_sim rail_mem_sim.launch.py params_file:=/path/to/my.yaml
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory('rail_mem_sim')
    schedule = LaunchConfiguration('schedule')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=os.path.join(share, 'config', 'sim_node.yaml'),
                              description='ROS parameters file for sim_node'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='simulated seconds per wall-clock second; 0 = as fast as possible'),
        DeclareLaunchArgument('schedule', default_value='',
                              description='param_node schedule (name in config/schedules or a file); empty: none'),
        Node(package='rail_mem_sim', executable='sim_node', name='sim_node', output='screen',
             parameters=[LaunchConfiguration('params_file'),
                         {'real_time_factor': LaunchConfiguration('real_time_factor')}]),
        Node(package='rail_mem_sim', executable='param_node', name='param_node', output='screen',
             arguments=['--schedule', schedule],
             condition=IfCondition(PythonExpression(["'", schedule, "' != ''"]))),
    ])
