<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>msgs_schema</name>
  <version>0.1.0</version>
  <description>Topic names, QoS profiles, labelled Float64MultiArray layouts and the validated-parameter helper shared by the project's nodes.</description>
  <maintainer email="maintainers@adaptive-control-ros.invalid">adaptive_control_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-pytest</exec_depend>  <!-- msgs_schema.testing, the graph tests' helpers -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>rosgraph_msgs</test_depend>  <!-- test_intra_process: /clock messages copied -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
