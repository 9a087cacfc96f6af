# slam/tracking: the geometric start (projective point-to-plane ICP of a 640x480 depth image
# against the previous one's, its default pyramid).
unislam_add_benchmark(bench_tracking SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_tracking.cpp DEPS unislam_tracking)
