"""Plant, planner and scenario publisher (and, optionally, a recorder) in one command.

    ros2 launch mobmanip_planner mobmanip.launch.py [namespace:=robot1] [scenario:=FILE] [case:=sim2]
        [goal:=true] [record:=run.mcap] [params_file:=share/mobmanip_planner/config/params.yaml]

Only for users who have ``ros2 launch``: every node also runs on its own
(``ros2 run mobmanip_planner mobmanip-planner``, or the console scripts ``mobmanip-planner``,
``mobmanip-plant``, ``mobmanip-scenario``, ``mobmanip-record``), and nothing in the package
imports this file. ``goal:=true`` makes the scenario node publish the scenario's goal once;
``record:=PATH.mcap`` starts ``mobmanip-record --output PATH.mcap``. All nodes share the
namespace, so ``namespace:=robot1`` puts a second robot beside the first.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node, PushRosNamespace

PACKAGE = "mobmanip_planner"


def _node(executable: str, **options) -> Node:
    """The package's console script ``executable``, run as the node of its name, logging to the screen."""
    return Node(
        package=PACKAGE, executable=executable, name=executable.replace("-", "_"), output="screen", **options
    )


def generate_launch_description():
    share = get_package_share_directory(PACKAGE)
    params_default = os.path.join(share, "config", "params.yaml")
    namespace = LaunchConfiguration("namespace")
    scenario = LaunchConfiguration("scenario")
    case = LaunchConfiguration("case")
    params_file = LaunchConfiguration("params_file")
    record = LaunchConfiguration("record")
    overrides = {"scenario": scenario, "case": case}
    nodes = GroupAction(
        [
            PushRosNamespace(namespace),
            _node(executable="mobmanip-plant", parameters=[params_file, overrides]),
            _node(executable="mobmanip-planner", parameters=[params_file, overrides]),
            _node(
                executable="mobmanip-scenario",
                parameters=[{"scenario": scenario}],
                arguments=["--goal"],
                condition=IfCondition(LaunchConfiguration("goal")),
            ),
            _node(
                executable="mobmanip-scenario",
                parameters=[{"scenario": scenario}],
                condition=UnlessCondition(LaunchConfiguration("goal")),
            ),
            _node(
                executable="mobmanip-record",
                arguments=["--output", record],
                condition=IfCondition(PythonExpression(["'", record, "' != ''"])),
            ),
        ]
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "namespace", default_value="", description="namespace of every node and topic"
            ),
            DeclareLaunchArgument(
                "scenario", default_value="", description="scenario YAML; empty: the paper's"
            ),
            DeclareLaunchArgument("case", default_value="sim2", description="case of the scenario"),
            DeclareLaunchArgument(
                "goal", default_value="false", description="publish the scenario's goal once"
            ),
            DeclareLaunchArgument("record", default_value="", description="record to this .mcap file"),
            DeclareLaunchArgument("params_file", default_value=params_default, description="params YAML"),
            nodes,
        ]
    )
