<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>simulation_interfaces</name>
  <version>1.0.0</version>
  <description>The simulation control part of the ROS 2 simulation_interfaces standard (services GetSimulatorFeatures, GetSimulationState, SetSimulationState, ResetSimulation, StepSimulation and the action SimulateSteps), written for rail_mem_sim from the standard's documented fields for machines without a ROS distribution that ships it.</description>
  <maintainer email="maintainers@rail-mem-sim.example.org">rail_mem_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
