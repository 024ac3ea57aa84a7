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
  <maintainer email="maintainer@example.com">mobmanip_planner maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- Not in rosdep as used here; installed with pip from requirements.txt:
       casadi (code generation of the planning law), mcap, mcap-ros2-support and rosbags
       (ROS-free MCAP recording and reading), matplotlib (mobmanip-plot). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
