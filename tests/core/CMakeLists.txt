# Unit tests of core/ (issue 2): each against an independent expectation (analytic cases,
# brute-force oracles, OpenCV as a second implementation, round trips).
unislam_add_test(test_core_se3 SOURCES test_se3.cpp DEPS unislam_core)
unislam_add_test(test_core_camera SOURCES test_camera.cpp DEPS unislam_core ${OpenCV_LIBS})
unislam_add_test(test_core_trajectory SOURCES test_trajectory.cpp DEPS unislam_core)
unislam_add_test(test_core_ply SOURCES test_ply.cpp DEPS unislam_core)
unislam_add_test(test_core_raycaster SOURCES test_raycaster.cpp DEPS unislam_core)
unislam_add_test(test_core_config SOURCES test_config.cpp DEPS unislam_core)
unislam_add_test(test_core_rng_parallel SOURCES test_rng_parallel.cpp DEPS unislam_core)
unislam_add_test(test_core_image_io SOURCES test_image_io_fileutil.cpp DEPS unislam_core ${OpenCV_LIBS} OpenEXR::OpenEXR)
unislam_add_test(test_core_status_log SOURCES test_status_log.cpp DEPS unislam_core)
unislam_add_test(test_core_background_writer SOURCES test_background_writer.cpp DEPS unislam_core)
