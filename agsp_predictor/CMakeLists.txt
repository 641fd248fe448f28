cmake_minimum_required(VERSION 3.10)
project(agsp_predictor)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(catkin REQUIRED)
find_package(Torch REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_predictor_core agsp_predictor_model)

# ROS-free core: prediction targets and predictors.
add_library(agsp_predictor_core src/naive_predictors.cpp src/sequence.cpp src/metrics.cpp src/kalman_predictor.cpp)
target_include_directories(agsp_predictor_core PUBLIC include)

# ROS-free core: the AGSP transformer (LibTorch stays inside agsp_model.cpp).
add_library(agsp_predictor_model src/agsp_model.cpp src/agsp_net.cpp src/agsp_fit.cpp)
target_include_directories(agsp_predictor_model PUBLIC include)
target_link_libraries(agsp_predictor_model PUBLIC agsp_predictor_core PRIVATE ${TORCH_LIBRARIES})

install(TARGETS agsp_predictor_core agsp_predictor_model
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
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
endif()
