cmake_minimum_required(VERSION 3.10)
project(agsp_predictor)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(catkin REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES agsp_predictor_core)

# ROS-free core: prediction targets and predictors.
add_library(agsp_predictor_core src/naive_predictors.cpp)
target_include_directories(agsp_predictor_core PUBLIC include)

install(TARGETS agsp_predictor_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_naive_predictors test/test_naive_predictors.cpp)
  target_link_libraries(test_naive_predictors GTest::gtest_main agsp_predictor_core)
endif()
