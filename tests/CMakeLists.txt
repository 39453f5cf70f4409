# one gtest binary per area (linking libtorch is slow); envs_tests never links torch.
# The `slow` label (cmake/VildTest.cmake): learning runs, SIGKILL/resume across processes,
# anything over ~10 s on the build machine (measured with ctest's timings); the rest is `unit`,
# which must stay under 3 minutes on 2 cores (tools/test.sh --fast).
set(VILD_SLOW_envs "")
set(VILD_SLOW_vild "")
set(VILD_SLOW_nets "")
set(VILD_SLOW_algorithms "VildTest.PosteriorAndNoiseUpdatesRecoverTheDemonstratorsNoise:BcTest.CoteachingIgnoresOutliersThatBiasBc:BcTest.BcdPretrainsThenRanksTheDemonstratorsNoise:BcTest.BcFitsALinearExpert")
set(VILD_SLOW_tools "VildCli.RunDirectoryHasCovarianceColumnsAndSummary:VildCli.ResumeContinuesExactly:VildCli.LearnsPendulumFromTheAuthorsData:VildCli.OnPolicy*:Baselines/IlMethods.*:InfoGailCli.*:IlMethodsSac.*:Train.ResumeAfterSigkillContinuesExactly:Train.OnPolicyResumeContinuesExactly:Train.AsyncEvaluationLogsTheSameRowsAndResumes:Train.SacImprovesPendulum:ExperimentRun.*:Train.WritesRunDirectoryFiles:*NoisyMethodsCli.*:BcndCli.*:BcCli.AsyncEvaluationLogsTheSameRowsAndResumes:BcCli.EvalAndExportOfEveryMethodAgreeWithDeploy:BcCli.EveryMethodWritesACompleteRunDirectory:BcCli.ResumeContinuesExactly:ExportOnPolicy.*:ExportTest.PythonTorchJitLoadMatchesCpp:ExportTest.DeployReturnsMatchEval:ExperimentRunOne.*:ExperimentStatus.*:V1Methods/OldRunReproduces.*:Methods/RewardCli.*")

file(GLOB ENV_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/envs/*_test.cc)
vild_add_test(envs_tests SOURCES ${ENV_TESTS} LIBS vild_envs SLOW "${VILD_SLOW_envs}")
# tests/envs/h5_test_util.h reads the shared VILD datasets (the envs library itself has no HDF5)
target_include_directories(envs_tests SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(envs_tests PRIVATE ${HDF5_C_LIBRARIES})

foreach(area vild nets algorithms tools)
  file(GLOB AREA_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cc)
  if(AREA_TESTS)
    vild_add_test(${area}_tests SOURCES ${AREA_TESTS} LIBS vild_cli SLOW "${VILD_SLOW_${area}}")
  endif()
endforeach()
# the autograd oracles of TRPO's and SAC's hand-written passes: test code, never a runtime path
target_sources(algorithms_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/algorithms/rl_oracles.cc)
if(TARGET tools_tests)
  add_dependencies(tools_tests vild vild_deploy)
  # tests/tools/run_loop_compat_test.cc reads its fixtures from the source tree
  target_compile_definitions(tools_tests PRIVATE VILD_SOURCE_DIR="${VILD_SOURCE_ROOT}")
endif()
add_subdirectory(reliability)  # the reliability catalogue (tests/reliability/README.md)

# SLURM (a one-node cluster on localhost) and MPI end to end: the real engines, label slow
file(GLOB CLUSTER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cluster/*_test.cc)
if(CLUSTER_TESTS)
  vild_add_test(cluster_tests SOURCES ${CLUSTER_TESTS} LIBS vild_cli LABELS slow)
  add_dependencies(cluster_tests vild)
endif()

# cmake/VildFindSharedDir.cmake's lookup order on made-up trees (cmake -P, no build needed)
add_test(NAME cmake.find_shared_dir
         COMMAND ${CMAKE_COMMAND} -DVILD_CMAKE_DIR=${VILD_SOURCE_ROOT}/cmake
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/find_shared_dir
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/find_shared_dir_test.cmake)
set_tests_properties(cmake.find_shared_dir PROPERTIES LABELS unit)
