<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mobmanip_planner</name>
  <version>0.1.0</version>
  <description>
    Motion planning for a nonholonomic mobile manipulator after Pajak and Pajak (2016):
    end-effector goal reaching with obstacle avoidance, manipulability maximisation and
    control limits, as ROS 2 nodes and as an offline simulated run recorded to MCAP.
  </description>
  <maintainer email="mobmanip-planner@users.noreply.github.com">Mobmanip Planner Maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS 2 (every key below resolves with rosdep on Jazzy) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ompl</exec_depend>
  <!-- Python libraries -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>casadi-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-trimesh</exec_depend>
  <!-- Installed with pip from requirements.txt (no rosdep key): OMPL's Python bindings (ompl),
       URDF robots other than the paper's (adam-robotics). -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <test_depend>python3-toppra-pip</test_depend>
  <!-- Tests only, with pip from requirements.txt: yourdfpy, mujoco, colcon-core, colcon-ros,
       colcon-python-setup-py; ray (the optional `pip install .[ray]` extra of mobmanip-sweep,
       tested in local mode). -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
