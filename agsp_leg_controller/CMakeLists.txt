cmake_minimum_required(VERSION 3.10)
project(agsp_leg_controller)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

set(AGSP_ROS_DEPS roscpp nodelet pluginlib agsp_msgs sensor_msgs nav_msgs std_msgs)
find_package(catkin REQUIRED COMPONENTS ${AGSP_ROS_DEPS})
find_package(Torch REQUIRED)
find_package(yaml-cpp REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_leg_controller_core agsp_policy_runtime agsp_leg_control
  CATKIN_DEPENDS agsp_msgs)

# ROS-free core: module view (observation layout, action mapping), plausibility limits, the
# state aggregator's rules, the suite's file checksum. No ROS library on any core link line
# (checked with ldd).
add_library(agsp_leg_controller_core src/module_view.cpp src/plausibility.cpp src/state_aggregator.cpp
  src/file_checksum.cpp)
target_include_directories(agsp_leg_controller_core PUBLIC include)

# ROS-free core: the exported actor's runtime (LibTorch stays inside the .cpp).
add_library(agsp_policy_runtime src/policy_runtime.cpp)
target_include_directories(agsp_policy_runtime PUBLIC include)
target_link_libraries(agsp_policy_runtime PUBLIC agsp_leg_controller_core PRIVATE ${TORCH_LIBRARIES} yaml-cpp)

# ROS-free core: one leg's control law (policy swap, exploration, rejection of bad input).
add_library(agsp_leg_control src/leg_controller.cpp)
target_include_directories(agsp_leg_control PUBLIC include)
target_link_libraries(agsp_leg_control PUBLIC agsp_policy_runtime agsp_leg_controller_core)

# ROS shell: LegControllerNodelet (one per leg) and the hardware state aggregator.
add_library(agsp_leg_controller_nodelets src/ros/leg_controller_nodelet.cpp src/ros/state_aggregator_nodelet.cpp)
target_include_directories(agsp_leg_controller_nodelets PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(agsp_leg_controller_nodelets agsp_leg_control ${catkin_LIBRARIES})
add_dependencies(agsp_leg_controller_nodelets ${catkin_EXPORTED_TARGETS})
install(TARGETS agsp_leg_control agsp_leg_controller_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

install(TARGETS agsp_leg_controller_core agsp_policy_runtime
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_module_view test/test_module_view.cpp)
  target_link_libraries(test_module_view GTest::gtest_main agsp_leg_controller_core)
  catkin_add_gtest(test_state_aggregator test/test_state_aggregator.cpp)
  target_link_libraries(test_state_aggregator GTest::gtest_main agsp_leg_controller_core)
  catkin_add_gtest(test_command_timing test/test_command_timing.cpp)
  target_include_directories(test_command_timing PRIVATE include)
  target_link_libraries(test_command_timing GTest::gtest_main)
  catkin_add_gtest(test_leg_controller test/test_leg_controller.cpp)
  target_compile_definitions(test_leg_controller PRIVATE AGSP_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/..")
  target_link_libraries(test_leg_controller GTest::gtest_main agsp_leg_control ${TORCH_LIBRARIES} pthread)
endif()
