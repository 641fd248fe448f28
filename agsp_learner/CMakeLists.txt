cmake_minimum_required(VERSION 3.10)
project(agsp_learner)

# Core dependencies only; the ROS shells add roscpp and agsp_msgs.
find_package(catkin REQUIRED COMPONENTS agsp_sim agsp_leg_controller agsp_predictor)
agsp_default_settings()  # from agsp_sim's CFG_EXTRAS
agsp_find_mujoco()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_learner_core
  CATKIN_DEPENDS agsp_sim agsp_leg_controller agsp_predictor)

include_directories(include ${catkin_INCLUDE_DIRS})

# ROS-free core.
add_library(agsp_learner_core src/env_adapter.cpp)
target_link_libraries(agsp_learner_core ${catkin_LIBRARIES})

add_executable(agsp_bench src/bench/bench_main.cpp src/bench/bench_env.cpp)
target_link_libraries(agsp_bench agsp_learner_core mujoco::mujoco ${catkin_LIBRARIES})

install(TARGETS agsp_learner_core agsp_bench
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_env_adapter test/test_env_adapter.cpp)
  target_link_libraries(test_env_adapter GTest::gtest_main agsp_learner_core ${catkin_LIBRARIES})
endif()
