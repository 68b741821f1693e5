<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>adaptive_control_ros</name>
  <version>0.1.0</version>
  <description>Adaptive computed-torque, auto-tuning PID, robust and self-tuning controllers, observer, bag recorder and analysis.</description>
  <maintainer email="maintainers@adaptive-control-ros.invalid">adaptive_control_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>msgs_schema</exec_depend>
  <exec_depend>plant_sim_ros</exec_depend>
  <exec_depend>trajectory_ros</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- no rosdep key in Jazzy (installed from requirements.txt / requirements.lock): dask distributed optuna foxglove-sdk foxglove-websocket imageio-ffmpeg -->

  <test_depend>python3-pytest</test_depend>
  <!-- no rosdep key in Jazzy (tests, from requirements.txt): mcap -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
