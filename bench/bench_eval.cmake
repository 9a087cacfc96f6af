# eval/ hot kernels: culling (rays/s), reconstruction metrics (points/s), SSIM / MS-SSIM (pixels/s).
unislam_add_benchmark(bench_eval SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_eval.cpp DEPS unislam_eval)
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/bench_eval.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
