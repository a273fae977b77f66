cmake_minimum_required(VERSION 3.8)
project(bogie_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ForceBlock.msg"
  "msg/ContactForceBlock.msg"
  "msg/StressBlock.msg"
  "msg/StressEnvelope.msg"
  "msg/FatigueState.msg"
  "srv/GetFatigueState.srv"
  "srv/ResetFatigue.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)

# colcon test: the round trip of every interface through the middleware (the same file
# that make test runs); its fixtures come from bogie_common's pytest plugin.
if(BUILD_TESTING)
  find_package(ament_cmake_pytest REQUIRED)
  ament_add_pytest_test(test_msgs_roundtrip test/test_msgs_roundtrip.py TIMEOUT 300)
endif()
ament_package()
