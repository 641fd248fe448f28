cmake_minimum_required(VERSION 3.10)
project(agsp_predictor)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# The ROS shell's dependencies first (saved), then the core's only: the cores link no ROS.
find_package(catkin REQUIRED COMPONENTS agsp_leg_controller agsp_msgs roscpp nodelet pluginlib)
set(AGSP_ROS_LIBRARIES ${catkin_LIBRARIES})
set(AGSP_ROS_INCLUDE_DIRS ${catkin_INCLUDE_DIRS})
find_package(catkin REQUIRED COMPONENTS agsp_leg_controller)
find_package(Torch REQUIRED)
find_package(yaml-cpp REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_predictor_core agsp_predictor_model
  CATKIN_DEPENDS agsp_leg_controller)

include_directories(include ${catkin_INCLUDE_DIRS})

# ROS-free core: tokens, pair buffers, metrics, the Kalman and naive predictors.
add_library(agsp_predictor_core src/naive_predictors.cpp src/sequence.cpp src/metrics.cpp
  src/kalman_predictor.cpp src/token_feed.cpp src/pair_set.cpp)
target_include_directories(agsp_predictor_core PUBLIC include)
target_link_libraries(agsp_predictor_core PUBLIC agsp_leg_controller_core)

# ROS-free core: the AGSP transformer and the DvPredictor family with export/import (LibTorch
# stays inside agsp_model.cpp and agsp_net.cpp).
add_library(agsp_predictor_model src/agsp_model.cpp src/agsp_net.cpp src/agsp_fit.cpp
  src/dv_predictor.cpp)
target_include_directories(agsp_predictor_model PUBLIC include)
target_link_libraries(agsp_predictor_model PUBLIC agsp_predictor_core
  PRIVATE ${TORCH_LIBRARIES} yaml-cpp)

# The predictor study: trains and scores predictors on recorded pair sets (agsp_rollouts).
add_executable(agsp_predictor_study src/agsp_predictor_study_main.cpp)
target_link_libraries(agsp_predictor_study agsp_predictor_model)

# ROS shell: the predictor nodelet (what a robot runs beside the leg controllers).
add_library(agsp_predictor_nodelet src/ros/predictor_nodelet.cpp)
target_include_directories(agsp_predictor_nodelet PRIVATE ${AGSP_ROS_INCLUDE_DIRS})
target_link_libraries(agsp_predictor_nodelet agsp_predictor_model agsp_policy_runtime
  ${AGSP_ROS_LIBRARIES})
add_dependencies(agsp_predictor_nodelet ${catkin_EXPORTED_TARGETS})

install(TARGETS agsp_predictor_core agsp_predictor_model agsp_predictor_nodelet agsp_predictor_study
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_naive_predictors test/test_naive_predictors.cpp)
  target_link_libraries(test_naive_predictors GTest::gtest_main agsp_predictor_core)
  catkin_add_gtest(test_predictor_core test/test_predictor_core.cpp)
  target_link_libraries(test_predictor_core GTest::gtest_main agsp_predictor_core)
  catkin_add_gtest(test_agsp_model test/test_agsp_model.cpp)
  target_link_libraries(test_agsp_model GTest::gtest_main agsp_predictor_model)
  # White-box: the hand-written training pass against LibTorch autograd (private header).
  catkin_add_gtest(test_agsp_net test/test_agsp_net.cpp)
  target_include_directories(test_agsp_net PRIVATE src)
  target_link_libraries(test_agsp_net GTest::gtest_main agsp_predictor_model ${TORCH_LIBRARIES})
  catkin_add_gtest(test_dv_predictor test/test_dv_predictor.cpp)
  target_link_libraries(test_dv_predictor GTest::gtest_main agsp_predictor_model)
endif()
