cmake_minimum_required(VERSION 3.10)
project(agsp_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs roscpp)
add_message_files(FILES AntState.msg LegCommand.msg PredictedDv.msg Transition.msg TransitionAck.msg
  TrainingStatus.msg PolicyUpdate.msg)
add_service_files(FILES Reset.srv LoadPolicy.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
# include/agsp_msgs/params.h: the start-up parameter helper every shell uses (header only).
catkin_package(INCLUDE_DIRS include CATKIN_DEPENDS message_runtime std_msgs geometry_msgs roscpp)
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(GTest REQUIRED)
  catkin_add_gtest(test_atomic_file test/test_atomic_file.cpp)
  target_include_directories(test_atomic_file PRIVATE include)
  target_link_libraries(test_atomic_file GTest::gtest_main)
endif()
