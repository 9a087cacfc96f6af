# Tests mirror the library folders (tests/<folder> tests <folder>/); a folder is added when the
# library it tests is built. integration/ runs the whole tool end to end. Helpers shared by all
# of them live in support/ (target unislam_test_support, linked by unislam_add_test).
add_subdirectory(support)
set(_test_dirs core:unislam_core datasets:unislam_datasets datasets/synth:unislam_synth
    slam/field:unislam_field slam/render:unislam_render slam/tracking:unislam_tracking
    slam/mapping:unislam_mapping slam/mesh:unislam_mesh slam/system:unislam_system
    eval:unislam_eval reports:unislam_reports integration:unislam_system apps/unislam:unislam)
foreach(pair ${_test_dirs})
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 dir)
  list(GET pair 1 lib)
  if(TARGET ${lib} AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
