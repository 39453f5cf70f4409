# vild_nets: torch::nn modules (MLP, policies, value and Q nets, reward, noise model, posterior)
file(GLOB VILD_NETS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(vild_nets STATIC ${VILD_NETS_SOURCES})
target_link_libraries(vild_nets PUBLIC vild_core)
vild_set_warnings(vild_nets)
# the GEMM kernels, one per instruction set; nets/gemm.cc picks one at run time (nets/gemm.h)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/gemm_avx512.cc PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-mavx512bw;-mavx2;-mfma;-O3;-Wno-maybe-uninitialized")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/gemm_avx2.cc PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-O3;-Wno-maybe-uninitialized")
