unislam_add_test(test_mapping_keyframes SOURCES test_keyframes.cpp test_covisibility.cpp test_schedule.cpp DEPS unislam_mapping)
if(TARGET unislam_tracking)
  unislam_add_test(test_mapping_mapper SOURCES test_mapper.cpp DEPS unislam_mapping TIMEOUT 300)
endif()
