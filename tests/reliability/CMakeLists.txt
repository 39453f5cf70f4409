# tests/reliability/: the reliability catalogue (README.md). reliability_tests are in-process and
# quick (label unit); reliability_slow_tests start build/vild and train small runs (label slow);
# reliability_fuzz_tests mutate real HDF5 files and read each copy in a child (label slow;
# VILD_FUZZ_ITERATIONS sets the copies per file).
file(GLOB RELIABILITY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
file(GLOB RELIABILITY_SLOW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_slowtest.cc)
file(GLOB RELIABILITY_FUZZ_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzztest.cc)
vild_add_test(reliability_tests SOURCES ${RELIABILITY_TESTS} LIBS vild_cli)
vild_add_test(reliability_slow_tests SOURCES ${RELIABILITY_SLOW_TESTS} LIBS vild_cli LABELS slow)
vild_add_test(reliability_fuzz_tests SOURCES ${RELIABILITY_FUZZ_TESTS} LIBS vild_cli LABELS slow)
add_dependencies(reliability_tests vild)
add_dependencies(reliability_slow_tests vild)
