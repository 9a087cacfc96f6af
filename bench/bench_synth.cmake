# Synthetic RGB-D rendering throughput (issue 3: <= 15 ms per 640x480 frame on one core).
unislam_add_benchmark(bench_synth SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_synth.cpp DEPS unislam_synth)
