cmake_minimum_required(VERSION 3.8)
project(myo_hand)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The ROS 2 Jazzy wheels on PyPI export *__rosidl_generator_py targets whose include
# directories name the wheel-building machine's Python and numpy headers; CMake's generate
# step fails on directories that do not exist. Keep only the ones that exist. On a regular
# ROS install every directory exists and this changes nothing.
foreach(_pkg geometry_msgs std_msgs builtin_interfaces)
  set(_target ${_pkg}::${_pkg}__rosidl_generator_py)
  if(TARGET ${_target})
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    set(_kept "")
    foreach(_dir IN LISTS _dirs)
      if(EXISTS "${_dir}")
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    set_property(TARGET ${_target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/EmgRaw.msg"
  "msg/UserIntent.msg"
  "msg/EmgFeatures.msg"
  "msg/SensingVector.msg"
  "msg/ControllerState.msg"
  "msg/ActuatorCommand.msg"
  "msg/Contact.msg"
  "msg/Contacts.msg"
  "msg/TaskStage.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

# The three pure-Python packages; the node executables (console scripts of setup.cfg)
# go to lib/${PROJECT_NAME}, where `ros2 run myo_hand <executable>` looks for them.
ament_python_install_package(emg_hand_sim
  SETUP_CFG setup.cfg
  SCRIPTS_DESTINATION lib/${PROJECT_NAME})
ament_python_install_package(emg_classifier SETUP_CFG tools/no_scripts.cfg)
ament_python_install_package(grasp_controller SETUP_CFG tools/no_scripts.cfg)

install(DIRECTORY config launch DESTINATION share/${PROJECT_NAME})

ament_export_dependencies(rosidl_default_runtime)
ament_package()
