# core: the shared vocabulary every other layer uses.
unislam_add_library(unislam_core
  SOURCES status.cpp log.cpp parallel.cpp progress.cpp se3.cpp camera.cpp frame.cpp
          image_io.cpp fileutil.cpp test_hook.cpp trajectory.cpp mesh.cpp raycaster.cpp config.cpp
  DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS embree ${OpenCV_LIBS} OpenEXR::OpenEXR yaml-cpp TBB::tbb)
