# use ccache when it is installed and no launcher was chosen
find_program(VILD_CCACHE ccache)
if(VILD_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${VILD_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${VILD_CCACHE})
endif()
