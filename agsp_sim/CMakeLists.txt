cmake_minimum_required(VERSION 3.10)
project(agsp_sim)
include(cmake/agsp_mujoco.cmake)
agsp_default_settings()

set(AGSP_ROS_DEPS roscpp nodelet pluginlib agsp_msgs geometry_msgs sensor_msgs visualization_msgs rosgraph_msgs tf2_ros diagnostic_msgs)
find_package(catkin REQUIRED COMPONENTS ${AGSP_ROS_DEPS})
agsp_find_mujoco()

# Exported: the ROS-free core (and agsp_msgs for the header-only conversions in ros/).
catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_sim_core
  CATKIN_DEPENDS agsp_msgs
  CFG_EXTRAS agsp_mujoco.cmake)

# ROS-free core: model generator, AntEnv and the stepping protocol. Nothing of ROS on its link
# line or include path (test_lockstep checks the built library with ldd).
add_library(agsp_sim_core src/ant_model.cpp src/ant_env.cpp src/lockstep.cpp)
target_include_directories(agsp_sim_core PUBLIC include)
target_link_libraries(agsp_sim_core PRIVATE mujoco::mujoco)

add_executable(agsp_env src/agsp_env_main.cpp)
target_link_libraries(agsp_env agsp_sim_core)

# ROS shell: the sim nodelet and its standalone node.
add_library(agsp_sim_nodelet src/ros/sim_nodelet.cpp)
target_include_directories(agsp_sim_nodelet PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(agsp_sim_nodelet agsp_sim_core ${catkin_LIBRARIES})
add_dependencies(agsp_sim_nodelet ${catkin_EXPORTED_TARGETS})
add_executable(sim_node src/ros/sim_node.cpp)
target_include_directories(sim_node PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(sim_node ${catkin_LIBRARIES})

install(TARGETS agsp_sim_nodelet sim_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(PROGRAMS scripts/record_in_run_dir DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch rviz config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

install(TARGETS agsp_sim_core agsp_env
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(urdfdom REQUIRED)
  catkin_add_gtest(test_ant_model test/test_ant_model.cpp)
  target_include_directories(test_ant_model PRIVATE ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(test_ant_model GTest::gtest_main agsp_sim_core mujoco::mujoco ${urdfdom_LIBRARIES})
  target_compile_definitions(test_ant_model PRIVATE AGSP_SIM_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  catkin_add_gtest(test_ant_env test/test_ant_env.cpp)
  target_link_libraries(test_ant_env GTest::gtest_main agsp_sim_core mujoco::mujoco)
  # No ROS include path or library: the protocol and its headers must build without them.
  catkin_add_gtest(test_lockstep test/test_lockstep.cpp)
  target_compile_definitions(test_lockstep PRIVATE AGSP_SIM_CORE_LIB="$<TARGET_FILE:agsp_sim_core>")
  target_link_libraries(test_lockstep GTest::gtest_main agsp_sim_core)
  catkin_add_gtest(test_agsp_env_cli test/test_agsp_env_cli.cpp)
  target_compile_definitions(test_agsp_env_cli PRIVATE AGSP_ENV_BIN="$<TARGET_FILE:agsp_env>")
  target_link_libraries(test_agsp_env_cli GTest::gtest_main)
  add_dependencies(test_agsp_env_cli agsp_env)
  catkin_add_gtest(test_ros_conversions test/test_ros_conversions.cpp)
  target_include_directories(test_ros_conversions PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_ros_conversions GTest::gtest_main agsp_sim_core ${catkin_LIBRARIES})
  add_dependencies(test_ros_conversions ${catkin_EXPORTED_TARGETS})
  # Behaviour through ROS (rostest; Python test nodes, each .test has a time-limit). They need
  # the nodelets and nodes of every package, so run them after the whole workspace is built.
  find_package(rostest REQUIRED)
  foreach(t closed_loop_4 closed_loop_8 safety bag_learner rviz_config sim_diagnostics truncation
          plausibility sim_time_stamps ros_training disabled_leg zero_shot)
    add_rostest(test/ros/${t}.test)
  endforeach()
endif()
