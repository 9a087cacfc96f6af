# core/ hot kernels: Embree camera render, single-ray cast, closest point, binary PLY read.
unislam_add_benchmark(bench_core SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_core.cpp DEPS unislam_core)
