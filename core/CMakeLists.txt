# core: the shared vocabulary every other layer uses.
unislam_add_library(unislam_core
  SOURCES status.cpp log.cpp parallel.cpp progress.cpp se3.cpp camera.cpp frame.cpp
          image_io.cpp fileutil.cpp output_dir.cpp background_writer.cpp test_hook.cpp trajectory.cpp mesh.cpp raycaster.cpp config.cpp
          build_info.cpp
  DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS embree ${OpenCV_LIBS} OpenEXR::OpenEXR yaml-cpp TBB::tbb)
# The build's provenance strings (core/build_info.h), generated apart so that a new commit
# recompiles one small file.
include(${PROJECT_SOURCE_DIR}/cmake/build_info.cmake)
target_sources(unislam_core PRIVATE ${UNISLAM_BUILD_INFO_SOURCES})
add_dependencies(unislam_core unislam_git_commit)
