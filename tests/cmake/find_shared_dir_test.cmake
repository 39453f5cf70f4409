# cmake -DVILD_CMAKE_DIR=<repo>/cmake -DWORK=<scratch dir> -P find_shared_dir_test.cmake
# vild_find_shared_dir (cmake/VildFindSharedDir.cmake) on made-up trees: the origin's ../shared, the
# tree's own ../shared before it, $VILD_SHARED_DIR before both, "" when there is none.
include(${VILD_CMAKE_DIR}/VildFindSharedDir.cmake)
find_program(GIT git REQUIRED)
unset(ENV{VILD_SHARED_DIR})
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}/a/shared" "${WORK}/b" "${WORK}/c" "${WORK}/env")

function(git_repo dir origin)
  execute_process(COMMAND ${GIT} init -q "${dir}" RESULT_VARIABLE rc)
  if(origin)
    execute_process(COMMAND ${GIT} -C "${dir}" remote add origin "${origin}" RESULT_VARIABLE rc2)
  endif()
  if(NOT rc EQUAL 0 OR (origin AND NOT rc2 EQUAL 0))
    message(FATAL_ERROR "git init/remote add failed in ${dir}")
  endif()
endfunction()

function(expect src want what)
  vild_find_shared_dir("${src}" got)
  if(NOT want STREQUAL "")
    get_filename_component(want "${want}" REALPATH)
  endif()
  if(NOT got STREQUAL want)
    message(FATAL_ERROR "${what}: vild_find_shared_dir(${src}) gave '${got}', expected '${want}'")
  endif()
  message(STATUS "ok: ${what}: '${got}' (${VILD_SHARED_DIR_FROM})")
endfunction()

git_repo("${WORK}/a/main" "")
git_repo("${WORK}/b/ci" "${WORK}/a/main")          # as `git clone /work/main $d/ci`
git_repo("${WORK}/b/ci_url" "file://${WORK}/a/main")
git_repo("${WORK}/b/ci_rel" "../../a/main")         # an origin relative to the clone
git_repo("${WORK}/c/ci" "https://example.invalid/vild.git")
git_repo("${WORK}/c/orphan" "")

expect("${WORK}/a/main" "${WORK}/a/shared" "../shared beside the tree")
expect("${WORK}/b/ci" "${WORK}/a/shared" "../shared beside a local origin")
expect("${WORK}/b/ci_url" "${WORK}/a/shared" "a file:// origin")
expect("${WORK}/b/ci_rel" "${WORK}/a/shared" "a relative origin")
expect("${WORK}/c/ci" "" "a remote origin, no ../shared")
expect("${WORK}/c/orphan" "" "no origin, no ../shared")
file(MAKE_DIRECTORY "${WORK}/b/shared")
expect("${WORK}/b/ci" "${WORK}/b/shared" "the tree's own ../shared before the origin's")
set(ENV{VILD_SHARED_DIR} "${WORK}/env")
expect("${WORK}/b/ci" "${WORK}/env" "\$VILD_SHARED_DIR before both")
