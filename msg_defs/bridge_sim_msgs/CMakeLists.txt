cmake_minimum_required(VERSION 3.8)
project(bridge_sim_msgs)

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# Workaround for the ROS 2 Jazzy PyPI wheels' include paths (see the file; a no-op in a normal install).
include("${CMAKE_CURRENT_SOURCE_DIR}/cmake/filter_missing_includes.cmake")
if(BRIDGE_SIM_FILTER_MISSING_INCLUDES)
  bridge_sim_filter_missing_include_dirs()
endif()
# ---------------------------------------------------------------------------------------------

set(msg_files
  "msg/WheelKinematics.msg"
  "msg/WheelContactForces.msg"
  "msg/BridgeResponse.msg"
  "msg/VehicleState.msg"
  "msg/BridgeModel.msg"
  "msg/ImpactEnvelope.msg"
  "msg/MeasuredValue.msg"
  "msg/MeasuredEnvelope.msg"
  "msg/CouplerState.msg"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  DEPENDENCIES std_msgs
)

# rosidl_generate_interfaces may find further packages (and so import further targets);
# filter again so those are covered as well before the generate step.
if(BRIDGE_SIM_FILTER_MISSING_INCLUDES)
  bridge_sim_filter_missing_include_dirs()
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
