# The firmware's portable libraries and the twin's parts, globbed (with
# CONFIGURE_DEPENDS) so that files added under firmware/lib/*/src or
# firmware/src/twin are picked up without touching this file.
#
#   wiiarm_firmware     every firmware/lib/<name>/src/**.cpp, include dirs of all
#   wiiarm_twin_parts   firmware/src/twin/*.cpp but main.cpp (scripted remote,
#                       replay input, ports): shared by the twin and the extension
#   wiiarm_twin         the twin program (firmware/src/twin/main.cpp)
#   wiiarm_kin          the solver CLI (firmware/src/tools/kin)
set(fw ${WIIARM_FIRMWARE_DIR})
set(warnings -Wall -Wextra)

# CONFIGURE_DEPENDS here too: a library added under firmware/lib (a branch
# merged into a checkout built before) re-runs the configure step; without
# it the old include list stayed and the build failed on the new header.
file(GLOB lib_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${fw}/lib/*)
set(fw_includes "")
set(fw_sources "")
foreach(dir ${lib_dirs})
  if(IS_DIRECTORY ${dir}/src)
    list(APPEND fw_includes ${dir}/src)
    file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/src/*.cpp ${dir}/src/*.c)
    list(APPEND fw_sources ${srcs})
  endif()
endforeach()
add_library(wiiarm_firmware STATIC ${fw_sources})
target_include_directories(wiiarm_firmware PUBLIC ${fw_includes})
target_link_libraries(wiiarm_firmware PUBLIC Eigen3::Eigen)
target_compile_options(wiiarm_firmware PRIVATE ${warnings})
set_target_properties(wiiarm_firmware PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB twin_sources CONFIGURE_DEPENDS ${fw}/src/twin/*.cpp)
list(FILTER twin_sources EXCLUDE REGEX "/main\\.cpp$")
add_library(wiiarm_twin_parts STATIC ${twin_sources})
target_include_directories(wiiarm_twin_parts PUBLIC ${fw}/src/twin)
target_link_libraries(wiiarm_twin_parts PUBLIC wiiarm_firmware util)  # util: openpty
target_compile_options(wiiarm_twin_parts PRIVATE ${warnings})
set_target_properties(wiiarm_twin_parts PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(wiiarm_twin ${fw}/src/twin/main.cpp)
target_link_libraries(wiiarm_twin PRIVATE wiiarm_twin_parts)
target_compile_options(wiiarm_twin PRIVATE ${warnings})
set_target_properties(wiiarm_twin PROPERTIES OUTPUT_NAME twin)

file(GLOB kin_sources CONFIGURE_DEPENDS ${fw}/src/tools/kin/*.cpp)
add_executable(wiiarm_kin ${kin_sources})
# The arm argument (a name or @FILE) is the twin's (firmware/src/twin/arm_argument.h).
target_sources(wiiarm_kin PRIVATE ${fw}/src/twin/arm_argument.cpp)
target_include_directories(wiiarm_kin PRIVATE ${fw}/src/twin)
target_link_libraries(wiiarm_kin PRIVATE wiiarm_firmware)
target_compile_options(wiiarm_kin PRIVATE ${warnings})
set_target_properties(wiiarm_kin PROPERTIES OUTPUT_NAME kin)
