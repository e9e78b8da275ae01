# Eigen 3: the system's (find_package, e.g. Debian's libeigen3-dev) when there
# is one, else the headers of the cmeel-eigen wheel, which pyproject.toml
# lists as a build requirement so that `pip install` needs no system package.
# WIIARM_EIGEN=pypi skips the system search (to prove the fallback works).
set(WIIARM_EIGEN "auto" CACHE STRING "where Eigen comes from: auto, system or pypi")
set_property(CACHE WIIARM_EIGEN PROPERTY STRINGS auto system pypi)

if(NOT WIIARM_EIGEN STREQUAL "pypi")
  find_package(Eigen3 3.3 CONFIG QUIET)
endif()
if(NOT TARGET Eigen3::Eigen AND NOT WIIARM_EIGEN STREQUAL "system")
  find_package(Python 3.11 REQUIRED COMPONENTS Interpreter)
  # cmeel wheels install a CMake prefix "cmeel.prefix" into site-packages;
  # look for it on the interpreter's path (the build environment's too).
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
      "import os, sys; print(next((os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix', 'share', 'eigen3'))), ''))"
    OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE WIIARM_CMEEL_PREFIX)
  if(WIIARM_CMEEL_PREFIX)
    find_package(Eigen3 3.3 CONFIG REQUIRED PATHS ${WIIARM_CMEEL_PREFIX} NO_DEFAULT_PATH)
  endif()
endif()
if(NOT TARGET Eigen3::Eigen)
  message(FATAL_ERROR "Eigen 3 not found (WIIARM_EIGEN=${WIIARM_EIGEN}): install libeigen3-dev, "
                      "or pip install cmeel-eigen into the building Python")
endif()
get_target_property(WIIARM_EIGEN_INCLUDE Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
message(STATUS "wiiarm: Eigen ${Eigen3_VERSION} from ${WIIARM_EIGEN_INCLUDE}")
