# slam/render: one tracking iteration (2000 rays x 42, pose gradient) and one mapping iteration
# (4000 rays x 42, all gradients + sparse Adam) on 1 and 2 threads.
unislam_add_benchmark(bench_render SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_render.cpp DEPS unislam_tracking)
