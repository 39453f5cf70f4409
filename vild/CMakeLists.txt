# vild_core: the framework (tensor bridge, replay buffer, demonstrations, loops, logging, ...)
file(GLOB VILD_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
find_package(ZLIB REQUIRED)  # CRC-32 of checkpoint files (vild/checkpoint_file.cc)
add_library(vild_core STATIC ${VILD_CORE_SOURCES})
target_include_directories(vild_core PUBLIC $<BUILD_INTERFACE:${VILD_SOURCE_ROOT}>)
# imported targets only (hdf5:: carries HDF5's include dirs and definitions), so the installed
# package finds them again with find_dependency (cmake/vildConfig.cmake.in)
target_link_libraries(vild_core PUBLIC vild_envs ${TORCH_LIBRARIES} fmt::fmt Eigen3::Eigen
  nlohmann_json::nlohmann_json hdf5::hdf5_cpp hdf5::hdf5 ZLIB::ZLIB ${CMAKE_DL_LIBS})  # dlsym: vild/blas_info.cc
vild_set_warnings(vild_core)
# the folder cmake/VildSharedDir.cmake found; only this file sees it (no rebuild of the rest
# when it changes)
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/shared_data.cc APPEND PROPERTY
  COMPILE_DEFINITIONS "VILD_CONFIGURED_SHARED_DIR=\"${VILD_SHARED_DIR}\"")
