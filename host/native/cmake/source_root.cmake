# Where the firmware sources and arm files are: next to host/CMakeLists.txt
# in an sdist (copied there by pyproject.toml's sdist.force-include), one
# level up in a checkout. One rule for both, so a wheel built from either is
# the same.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/lib)
  set(WIIARM_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
elseif(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/lib)
  get_filename_component(WIIARM_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
else()
  message(FATAL_ERROR "firmware sources not found: expected ${CMAKE_CURRENT_SOURCE_DIR}/firmware "
                      "(an sdist) or ${CMAKE_CURRENT_SOURCE_DIR}/../firmware (a checkout)")
endif()
set(WIIARM_FIRMWARE_DIR ${WIIARM_SOURCE_ROOT}/firmware)
set(WIIARM_ARMS_DIR ${WIIARM_SOURCE_ROOT}/arms)
if(NOT DEFINED WIIARM_VERSION)
  set(WIIARM_VERSION "${SKBUILD_PROJECT_VERSION}")
endif()
if(WIIARM_VERSION STREQUAL "")
  set(WIIARM_VERSION "0+inplace")
endif()
message(STATUS "wiiarm: firmware sources from ${WIIARM_FIRMWARE_DIR}")
