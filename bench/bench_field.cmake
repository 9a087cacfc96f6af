# slam/field hot kernels: hash grid forward/backward (2^16, 2^19), decoder forward+backward.
unislam_add_benchmark(bench_field SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_field.cpp DEPS unislam_field)
