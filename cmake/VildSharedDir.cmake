# VILD_SHARED_DIR: the folder with the authors' data (datasets/vild/TRAJ_h5, reference_results,
# docs/env_dims.tsv, bench/peer). The tests read it, and `vild` uses it by default
# (vild::shared_data_dir(), which $VILD_SHARED_DIR overrides when the program runs). Looked up once, at
# configure time, in this order:
#   1. $VILD_SHARED_DIR, or -DVILD_SHARED_DIR=DIR
#   2. ../shared beside the source tree
#   3. ../shared beside the repository this one was cloned from, when its origin is a local folder
#      (`git clone /work/main /tmp/x/ci` finds /work/shared)
# Not found: a warning, and the tests that need the data skip (or fail with CI=true).
set(VILD_SHARED_DIR "" CACHE PATH
    "The authors' shared data (datasets/vild/TRAJ_h5, reference_results, docs); empty: looked up")

include(VildFindSharedDir)

if(VILD_SHARED_DIR AND IS_DIRECTORY "${VILD_SHARED_DIR}" AND "$ENV{VILD_SHARED_DIR}" STREQUAL "")
  set(VILD_SHARED_DIR_FROM "the cache (-DVILD_SHARED_DIR)")
else()
  if(VILD_SHARED_DIR AND "$ENV{VILD_SHARED_DIR}" STREQUAL "")
    message(WARNING "VILD_SHARED_DIR='${VILD_SHARED_DIR}' is not a directory; looking it up again")
  endif()
  vild_find_shared_dir("${CMAKE_SOURCE_DIR}" found)
  set(VILD_SHARED_DIR "${found}" CACHE PATH "" FORCE)
endif()

if(VILD_SHARED_DIR)
  if(NOT IS_DIRECTORY "${VILD_SHARED_DIR}/datasets/vild/TRAJ_h5")
    message(WARNING "VILD_SHARED_DIR='${VILD_SHARED_DIR}' has no datasets/vild/TRAJ_h5: the tests "
                    "that read the authors' data will skip (or fail with CI=true)")
  endif()
  message(STATUS "vild: shared data in ${VILD_SHARED_DIR} (from ${VILD_SHARED_DIR_FROM})")
else()
  message(WARNING "vild: the shared data (datasets/vild/TRAJ_h5, reference_results, docs) was not "
                  "found: not in \$VILD_SHARED_DIR, not in ../shared beside ${CMAKE_SOURCE_DIR}, "
                  "not beside a local git origin. The tests that read it will skip (fail with "
                  "CI=true). Fix: configure with -DVILD_SHARED_DIR=/path/to/shared or export "
                  "VILD_SHARED_DIR.")
endif()
