# one gtest binary per area (linking libtorch is slow); envs_tests never links torch
file(GLOB ENV_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/envs/*_test.cc)
vild_add_test(envs_tests SOURCES ${ENV_TESTS} LIBS vild_envs)

foreach(area vild nets algorithms tools)
  file(GLOB AREA_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cc)
  if(AREA_TESTS)
    vild_add_test(${area}_tests SOURCES ${AREA_TESTS} LIBS vild_cli)
  endif()
endforeach()
if(TARGET tools_tests)
  add_dependencies(tools_tests vild)
endif()
