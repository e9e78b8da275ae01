# ccache when it is installed (repeated developer and CI builds); the build
# never needs it. WIIARM_CCACHE=OFF to compile without.
option(WIIARM_CCACHE "use ccache if found" ON)
if(WIIARM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(WIIARM_CCACHE_PROGRAM ccache)
  if(WIIARM_CCACHE_PROGRAM)
    set(CMAKE_C_COMPILER_LAUNCHER ${WIIARM_CCACHE_PROGRAM})
    set(CMAKE_CXX_COMPILER_LAUNCHER ${WIIARM_CCACHE_PROGRAM})
  endif()
endif()
