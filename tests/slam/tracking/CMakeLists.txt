# Tests of slam/tracking: the pose parametrisation's derivatives, and the tracker on a small
# analytic scene (tests/support/analytic_room.h).
unislam_add_test(test_tracking_pose SOURCES test_pose.cpp DEPS unislam_tracking)
unislam_add_test(test_tracking_tracker SOURCES test_tracker.cpp DEPS unislam_tracking TIMEOUT 300)
unislam_add_test(test_tracking_depth_icp SOURCES test_depth_icp.cpp DEPS unislam_tracking)
