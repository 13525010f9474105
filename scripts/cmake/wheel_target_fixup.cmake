# Injected with -DCMAKE_PROJECT_INCLUDE by scripts/_env.py when ship_interfaces is built against
# ROS 2 Jazzy from PyPI wheels (it is not used in an ordinary colcon workspace).
#
# The wheels' exported CMake targets carry include directories of the machine that built them
# (/opt/python/cpXY-cpXY/include/pythonX.Y and that machine's numpy include directory), so
# CMake's generate step refuses them. Once the whole project has been read, point every such
# path of every imported target at this interpreter's include directory and numpy's.

function(_ship_fix_wheel_include_dirs)
  if(NOT DEFINED SHIP_PYTHON_INCLUDE_DIR OR NOT DEFINED SHIP_NUMPY_INCLUDE_DIR)
    message(FATAL_ERROR "wheel_target_fixup.cmake needs SHIP_PYTHON_INCLUDE_DIR and SHIP_NUMPY_INCLUDE_DIR")
  endif()
  get_directory_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_fixed "")
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^/opt/python/[^/]+/include/python")
        set(_d "${SHIP_PYTHON_INCLUDE_DIR}")
      elseif(_d MATCHES "^/opt/python/.*/site-packages/numpy/")
        set(_d "${SHIP_NUMPY_INCLUDE_DIR}")
      endif()
      list(APPEND _fixed "${_d}")
    endforeach()
    set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endforeach()
endfunction()

cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _ship_fix_wheel_include_dirs)
