# Tests of slam/render: compositing and sampling; the losses' backward chain and fitting a field
# to an analytic scene go through the pose (slam/tracking/pose.h), so they need that library.
unislam_add_test(test_slam_composite SOURCES test_composite.cpp DEPS unislam_render)
unislam_add_test(test_slam_sampling SOURCES test_sampling.cpp DEPS unislam_render)
unislam_add_test(test_slam_losses SOURCES test_losses.cpp DEPS unislam_tracking)
unislam_add_test(test_slam_fitting SOURCES test_fitting.cpp DEPS unislam_tracking TIMEOUT 300)
