# The firmware's native core for the host package (`pip install ./host`):
#
#   wiiarm._native        Python extension (nanobind): the solver per arm and
#                         the application loop in-process (host/native/)
#   wiiarm/_bin/twin      the native twin program (pty console, fast mode,
#                         replay), the same as PlatformIO's `pio run -e twin`
#   wiiarm/_bin/kin       the solver CLI behind `wiiarm fk/ik`
#   wiiarm/data/arms      the arm files, as package data
#
# Everything is compiled from firmware/lib and firmware/src/{twin,tools/kin}:
# the same sources the ESP32 firmware and PlatformIO build, never a copy of
# them. From a checkout they are ../firmware; in an sdist they sit next to
# this file (pyproject.toml's sdist.force-include puts them there).
#
# Built by scikit-build-core during `pip install`, or in place for a checkout
# by `python3 -m wiiarm.native build` (what tests/run_all.sh does).
cmake_minimum_required(VERSION 3.18)
project(wiiarm_native LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS ON)  # gnu++17, as platformio.ini builds it
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# -O2 without NDEBUG, as platformio.ini builds the twin: the extension's
# results are meant to be bit-identical to the twin program's.
set(CMAKE_C_FLAGS_RELEASE "-O2")
set(CMAKE_CXX_FLAGS_RELEASE "-O2")

include(native/cmake/compiler_cache.cmake)
include(native/cmake/source_root.cmake)
include(native/cmake/eigen.cmake)
include(native/cmake/firmware.cmake)

# --- the Python extension --------------------------------------------------
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR)
  # Outside scikit-build-core (the in-place build): ask the interpreter.
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT
    RESULT_VARIABLE nanobind_found)
  if(NOT nanobind_found EQUAL 0)
    message(FATAL_ERROR "nanobind is not installed for ${Python_EXECUTABLE}: pip install nanobind")
  endif()
endif()
find_package(nanobind CONFIG REQUIRED)

file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/*.cpp)
# NOMINSIZE: optimise the bindings for speed (per-call overhead), not size.
nanobind_add_module(_native NOMINSIZE ${binding_sources})
target_link_libraries(_native PRIVATE wiiarm_twin_parts wiiarm_firmware)
target_compile_options(_native PRIVATE -Wall -Wextra)
target_compile_definitions(_native PRIVATE WIIARM_PACKAGE_VERSION="${WIIARM_VERSION}")

# --- install layout (the wheel's, or host/ for the in-place build) ---------
install(TARGETS _native LIBRARY DESTINATION wiiarm COMPONENT native)
install(TARGETS wiiarm_twin wiiarm_kin RUNTIME DESTINATION wiiarm/_bin COMPONENT native)
# A checkout reads ../arms directly: only wheels carry a copy.
install(DIRECTORY ${WIIARM_ARMS_DIR}/ DESTINATION wiiarm/data/arms COMPONENT data
        FILES_MATCHING PATTERN "*.toml")
