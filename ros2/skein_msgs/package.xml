<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>skein_msgs</name>
  <version>0.1.0</version>
  <description>skein's messages for ROS 2 tools: wire-identical to skein's IDL (idl/skein.idl), so that
    ros2 topic echo, rosbag2 and rviz read a skein swarm flown with dds.naming: ros2.</description>
  <maintainer email="skein@localhost">skein</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
