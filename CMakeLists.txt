cmake_minimum_required(VERSION 3.16)
project(vild VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VILD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VILD_BUILD_TOOLS "Build the command-line program and benchmarks" ON)
option(VILD_WERROR "Treat warnings in our targets as errors" OFF)
set(VILD_SANITIZE "" CACHE STRING "Sanitizers to enable: address,undefined | thread | empty")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(VildWarnings)
include(VildSanitizers)
include(VildCcache)
include(VildSharedDir)  # VILD_SHARED_DIR: the authors' data, for the tests and vild::shared_data_dir()

find_package(Threads REQUIRED)
find_package(mujoco REQUIRED)
find_package(box2d REQUIRED)
find_package(fmt REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Torch REQUIRED)

# our code is included as <envs/...>, <vild/...>, <nets/...>, <algorithms/...>
set(VILD_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(VILD_VERSION ${PROJECT_VERSION})
# generated headers (vild/version_macros.h), installed beside the others
set(VILD_GENERATED_INCLUDE_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/include)
configure_file(cmake/version_macros.h.in ${VILD_GENERATED_INCLUDE_DIR}/vild/version_macros.h @ONLY)

add_subdirectory(envs)
add_subdirectory(vild vild_core)  # build/vild is the program, not this folder
add_subdirectory(nets)
add_subdirectory(algorithms)
if(VILD_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
# cmake --install, the CMake package (find_package(vild)), CPack (cpack -G DEB); docs/library.md
include(VildInstall)
if(VILD_BUILD_TESTS)
  enable_testing()
  include(VildTest)
  add_subdirectory(tests)
  include(VildPackageTests)  # install + examples/ against the installed package, headers alone, .deb
endif()
