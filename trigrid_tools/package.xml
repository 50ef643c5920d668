<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trigrid_tools</name>
  <version>0.1.0</version>
  <description>trigrid tools, kept out of the nodes: the trigrid command line, bag reading, inspect, pictures (matplotlib) and sweeps (local or Dask).</description>
  <maintainer email="dev@trigrid.invalid">trigrid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>trigrid_agent</exec_depend>
  <exec_depend>trigrid_world</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
