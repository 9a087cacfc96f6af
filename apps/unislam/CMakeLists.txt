# The single command-line tool. Each subcommand lives in its own cmd_*.cpp that registers itself
# (see commands.h) and is compiled in when the library it needs is built.
add_executable(unislam main.cpp commands.cpp)
target_link_libraries(unislam PRIVATE unislam_flags unislam_core CLI11::CLI11)
target_include_directories(unislam PRIVATE ${PROJECT_SOURCE_DIR})

# unislam_add_command(cmd_file.cpp lib ...): adds the subcommand when its libraries exist.
function(unislam_add_command file)
  foreach(lib ${ARGN})
    if(NOT TARGET ${lib})
      return()
    endif()
  endforeach()
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${file}")
    target_sources(unislam PRIVATE ${file})
    target_link_libraries(unislam PRIVATE ${ARGN})
  endif()
endfunction()

unislam_add_command(cmd_dataset.cpp unislam_datasets)
unislam_add_command(cmd_synth.cpp unislam_synth)
unislam_add_command(cmd_run.cpp unislam_system unislam_tracking unislam_mesh unislam_datasets)
unislam_add_command(cmd_eval.cpp unislam_eval unislam_datasets)
# The culling cameras of `eval mesh`, which `demo` uses as well.
unislam_add_command(eval_cameras.cpp unislam_eval unislam_datasets)
unislam_add_command(cmd_report.cpp unislam_reports)
unislam_add_command(cmd_demo.cpp unislam_synth unislam_system unislam_tracking unislam_reports unislam_datasets unislam_eval)
