# the `vild` command-line program (build/vild): thin mains over the library
file(GLOB VILD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_library(vild_cli STATIC ${VILD_CLI_SOURCES})
target_link_libraries(vild_cli PUBLIC vild_algorithms CLI11::CLI11)
vild_set_warnings(vild_cli)

add_executable(vild vild_main.cc)
target_link_libraries(vild PRIVATE vild_cli)
set_target_properties(vild PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
vild_set_warnings(vild)
