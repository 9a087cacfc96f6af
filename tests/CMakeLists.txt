# Tests mirror the module folders; a folder is added when the library it tests is built.
set(_test_dirs core:unislam_core datasets:unislam_datasets synth:unislam_synth slam:unislam_field tracking:unislam_tracking mesh:unislam_mesh mapping:unislam_mapping system:unislam_system
    eval:unislam_eval reports:unislam_reports integration:unislam_system apps:unislam)
foreach(pair ${_test_dirs})
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 dir)
  list(GET pair 1 lib)
  if(TARGET ${lib} AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
