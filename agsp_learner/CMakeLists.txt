cmake_minimum_required(VERSION 3.10)
project(agsp_learner)

# The ROS shells' dependencies first (saved), then the core's only: the core links no ROS.
find_package(catkin REQUIRED COMPONENTS agsp_sim agsp_leg_controller agsp_predictor agsp_msgs roscpp rosbag nodelet pluginlib)
set(AGSP_ROS_LIBRARIES ${catkin_LIBRARIES})
set(AGSP_ROS_INCLUDE_DIRS ${catkin_INCLUDE_DIRS})
find_package(catkin REQUIRED COMPONENTS agsp_sim agsp_leg_controller agsp_predictor)
agsp_default_settings()  # from agsp_sim's CFG_EXTRAS
agsp_find_mujoco()
find_package(Torch REQUIRED)
find_package(yaml-cpp REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_learner_core
  CATKIN_DEPENDS agsp_sim agsp_leg_controller agsp_predictor)

include_directories(include ${catkin_INCLUDE_DIRS})

# ROS-free core: its link line names the suite's core libraries only, no ROS library. Only
# td3.cpp includes LibTorch (compiling it costs tens of seconds).
add_library(agsp_learner_core
  src/env_adapter.cpp src/evaluator.cpp src/replay_buffer.cpp src/rollout.cpp src/rollouts.cpp
  src/td3.cpp src/train_config.cpp src/trainer.cpp)
target_link_libraries(agsp_learner_core
  PUBLIC agsp_sim_core agsp_leg_controller_core agsp_policy_runtime agsp_predictor_model
  PRIVATE ${TORCH_LIBRARIES} yaml-cpp)

add_executable(agsp_train src/agsp_train_main.cpp)
target_link_libraries(agsp_train agsp_learner_core)
add_executable(agsp_eval src/agsp_eval_main.cpp)
target_link_libraries(agsp_eval agsp_learner_core)
add_executable(agsp_rollouts src/agsp_rollouts_main.cpp)
target_link_libraries(agsp_rollouts agsp_learner_core)
add_executable(agsp_bench src/bench/bench_main.cpp src/bench/bench_env.cpp src/bench/bench_td3.cpp
  src/bench/bench_predictor.cpp src/bench/bench_ros.cpp)
target_include_directories(agsp_bench PRIVATE ${AGSP_ROS_INCLUDE_DIRS})
target_link_libraries(agsp_bench agsp_learner_core mujoco::mujoco ${TORCH_LIBRARIES} ${AGSP_ROS_LIBRARIES})

# ROS shell: the learner node (live or from a bag).
add_executable(learner_node src/ros/learner_node.cpp)
target_include_directories(learner_node PRIVATE ${AGSP_ROS_INCLUDE_DIRS})
target_link_libraries(learner_node agsp_learner_core ${AGSP_ROS_LIBRARIES})
add_dependencies(learner_node ${catkin_EXPORTED_TARGETS})

install(TARGETS agsp_learner_core agsp_train agsp_eval agsp_bench agsp_rollouts learner_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_env_adapter test/test_env_adapter.cpp)
  target_link_libraries(test_env_adapter GTest::gtest_main agsp_learner_core)
  catkin_add_gtest(test_replay_buffer test/test_replay_buffer.cpp)
  target_link_libraries(test_replay_buffer GTest::gtest_main agsp_learner_core)
  catkin_add_gtest(test_td3 test/test_td3.cpp)
  target_link_libraries(test_td3 GTest::gtest_main agsp_learner_core)
  # The trainer's tests by subject (test_util.h: a small, fast config and file helpers).
  foreach(t test_train_config test_checkpoint test_export test_predictor_in_training
      test_trainer_external test_rollout test_learning test_progress)
    catkin_add_gtest(${t} test/${t}.cpp)
    target_link_libraries(${t} GTest::gtest_main agsp_learner_core yaml-cpp)
  endforeach()
  target_compile_definitions(test_train_config PRIVATE AGSP_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/..")
  target_link_libraries(test_export agsp_leg_control)  # a leg module loads the exports
  catkin_add_gtest(test_ros_step test/test_ros_step.cpp)
  target_include_directories(test_ros_step PRIVATE ${AGSP_ROS_INCLUDE_DIRS})
  target_link_libraries(test_ros_step GTest::gtest_main agsp_learner_core ${AGSP_ROS_LIBRARIES})
  add_dependencies(test_ros_step ${catkin_EXPORTED_TARGETS})
endif()
