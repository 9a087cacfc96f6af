# eval: scores files on disk (trajectories, meshes, images) under the named protocols of
# docs/evaluation.md. Depends on core only, so it can score any system's output.
# CGAL (and its -frounding-math) is confined to mesh_ops.cpp, built as an object library; OpenCV's
# DNN module (LPIPS with a user's network) to lpips.cpp.
add_library(unislam_eval_cgal OBJECT mesh_ops.cpp)
target_link_libraries(unislam_eval_cgal PRIVATE unislam_flags unislam_core CGAL::CGAL)
target_include_directories(unislam_eval_cgal PRIVATE ${PROJECT_SOURCE_DIR})

unislam_add_library(unislam_eval
  SOURCES stats.cpp association.cpp trajectory_metrics.cpp surface_sampling.cpp knn.cpp
          recon_metrics.cpp icp.cpp culling.cpp depth_l1.cpp image_metrics.cpp
          protocol.cpp input_file.cpp result_json.cpp text_table.cpp traj_pipeline.cpp mesh_pipeline.cpp
          depth_pipeline.cpp render_pipeline.cpp lpips.cpp unseen_points.cpp $<TARGET_OBJECTS:unislam_eval_cgal>
  DEPS unislam_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS nanoflann::nanoflann $<LINK_ONLY:CGAL::CGAL> opencv_dnn)
# GCC 12 false positive inside its own avx512fintrin.h on Eigen 3-vectors (cf. cmake/unislam.cmake).
set_source_files_properties(trajectory_metrics.cpp icp.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
