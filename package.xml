<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wave_mpc_ros</name>
  <version>0.1.0</version>
  <description>Wave-aware station keeping for a SeaBotix vLBV300 ROV under ocean waves:
    Linear Wave Theory from buoy data, the vehicle model, PD and Model Predictive
    Control, as ROS 2 nodes with MCAP recording.</description>
  <maintainer email="maintainers@users.noreply.wavempcros.example">wave_mpc_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every third-party import of the package and its launch file, by rosdep key
       (keys checked against ros/rosdistro's rosdep/*.yaml; test/test_package.py
       checks that each import has one here). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-h5py</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- mcap-ros2-support (a pip key) brings mcap (imported as mcap and mcap_ros2).
       lz4, which mcap needs to write and read our LZ4 chunks, has no rosdep key:
       requirements.txt pins it (pip install lz4). -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- dask and distributed (wave-mpc campaign's engine) have no rosdep key in
       ros/rosdistro's python.yaml: requirements.txt pins them (pip install). -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <doc_depend>python3-sphinx</doc_depend>
  <doc_depend>python3-myst-parser</doc_depend>
  <doc_depend>python3-sphinx-rtd-theme</doc_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-psutil</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
