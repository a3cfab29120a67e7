# A ROS 2 interface package (colcon build in a ROS 2 workspace): skein's messages, generated
# from idl/skein.idl by scripts/ros2_interfaces.py. Not part of skein's own build.
cmake_minimum_required(VERSION 3.8)
project(skein_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Vec3.msg msg/Vec3f.msg msg/Vec2.msg msg/SlotOf.msg
  msg/VehicleState.msg msg/CompactVehicleState.msg msg/FormationReference.msg msg/LeaderTrajectory.msg
  msg/MissionCommand.msg msg/Presence.msg)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
