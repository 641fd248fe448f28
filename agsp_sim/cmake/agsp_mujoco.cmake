# Finds MuJoCo and repairs libmujoco-dev 2.2.2's imported target, which lists
# /usr/include/libqhull_r/ (present only with libqhull-dev) as an include path
# and makes CMake's generate step fail without it. Exported to dependent
# packages through catkin's CFG_EXTRAS so every package uses the same fix.
macro(agsp_find_mujoco)
  find_package(mujoco REQUIRED)
  get_target_property(_agsp_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  if(_agsp_mj_inc)
    list(FILTER _agsp_mj_inc EXCLUDE REGEX "qhull")
    set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_agsp_mj_inc}")
  endif()
endmacro()

# Shared compile settings of the suite's packages.
macro(agsp_default_settings)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  add_compile_options(-Wall -Wextra -Wno-unused-parameter)
endmacro()
