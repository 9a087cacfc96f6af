unislam_add_test(test_system_options SOURCES test_options.cpp DEPS unislam_system)
if(TARGET unislam_tracking AND TARGET unislam_synth)
  unislam_add_test(test_system_run SOURCES test_run.cpp DEPS unislam_system unislam_synth LABELS integration
                   TIMEOUT 900)
endif()
unislam_add_test(test_system_configs SOURCES test_configs.cpp DEPS unislam_system)
