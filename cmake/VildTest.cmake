include(GoogleTest)
find_package(GTest REQUIRED)
# vild_add_test(name SOURCES ... LIBS ... [LABELS ...] [SLOW filter]): one gtest binary, tests
# discovered by CTest. Its tests get the label `unit` (fast, run on every change: tools/test.sh
# --fast); those matching the gtest filter SLOW (e.g. "VildCli.*:Rl.Learns*") get `slow`
# (learning runs, SIGKILL/resume across processes, anything over ~10 s).
function(vild_add_test name)
  cmake_parse_arguments(ARG "" "SLOW" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${VILD_SOURCE_ROOT})
  target_compile_definitions(${name} PRIVATE
    VILD_SHARED_DIR="${VILD_SHARED_DIR}"  # cmake/VildSharedDir.cmake
    VILD_BUILD_DIR="${CMAKE_BINARY_DIR}")
  vild_set_warnings(${name})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(ARG_SLOW)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 TEST_FILTER "-${ARG_SLOW}"
                         PROPERTIES LABELS "${ARG_LABELS}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 TEST_FILTER "${ARG_SLOW}"
                         PROPERTIES LABELS slow)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()
