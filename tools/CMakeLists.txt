# the `vild` command-line program (build/vild): thin mains over the library
file(GLOB VILD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*.cc)
add_library(vild_cli STATIC ${VILD_CLI_SOURCES})
find_package(ZLIB REQUIRED)  # the authors' gzipped curves (tools/experiment/reference.cc)
target_link_libraries(vild_cli PUBLIC vild_algorithms CLI11::CLI11 PRIVATE ZLIB::ZLIB)
vild_set_warnings(vild_cli)
# where `vild experiment run NAME` finds the shipped specs when the binary is not in build/
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/experiment/spec.cc PROPERTIES
  COMPILE_DEFINITIONS "VILD_SPEC_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/experiments\"")

add_executable(vild vild_main.cc)
target_link_libraries(vild PRIVATE vild_cli)
set_target_properties(vild PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
vild_set_warnings(vild)

# build/vild_deploy: runs a TorchScript policy of `vild export` with LibTorch and the envs only
add_executable(vild_deploy deploy_example.cc)
target_link_libraries(vild_deploy PRIVATE vild_envs ${TORCH_LIBRARIES})
target_include_directories(vild_deploy PRIVATE ${VILD_SOURCE_ROOT})
set_target_properties(vild_deploy PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
vild_set_warnings(vild_deploy)

# build/vild_bench_allreduce: the cost of a Gloo allreduce between two local ranks, for the
# data-parallel question of docs/scaling.md; built when Debian's libgloo-dev headers are there
find_path(VILD_GLOO_INCLUDE gloo/algorithm.h)
if(VILD_GLOO_INCLUDE)
  add_executable(vild_bench_allreduce bench/allreduce_bench.cc)
  target_link_libraries(vild_bench_allreduce PRIVATE ${TORCH_LIBRARIES})
  set_target_properties(vild_bench_allreduce PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  vild_set_warnings(vild_bench_allreduce)
endif()
