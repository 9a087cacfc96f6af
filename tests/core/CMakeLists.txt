unislam_add_test(test_core_se3 SOURCES test_se3.cpp DEPS unislam_core)
