cmake_minimum_required(VERSION 3.16)
# The ROS 2 simulation_interfaces standard (the part rail_mem_sim serves), for the venv route
# where no ROS distribution provides it. A full ROS install uses its own package instead.
project(simulation_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Result.msg"
  "msg/SimulationState.msg"
  "msg/SimulatorFeatures.msg"
  "srv/GetSimulatorFeatures.srv"
  "srv/GetSimulationState.srv"
  "srv/SetSimulationState.srv"
  "srv/ResetSimulation.srv"
  "srv/StepSimulation.srv"
  "action/SimulateSteps.action"
  DEPENDENCIES action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
