# The build's provenance for stats.json (core/build_info.h): two generated sources with only
# strings in them, so that a changed commit or flag recompiles one small file, never the tree.
#  - $BUILD_DIR/generated/build_config.cpp (from cmake/build_config.cpp.in, at configure
#    time): compiler id and version, build type, the C++ flags (CMAKE_CXX_FLAGS, those of the
#    build type and unislam_flags' options) and whether UNISLAM_NATIVE put -march=native in them.
#  - $BUILD_DIR/generated/git_commit.cpp (cmake/write_git_commit.cmake, at configure time and
#    before every build): `git describe --always --dirty`, or "unknown".
# Sets UNISLAM_BUILD_INFO_SOURCES and the target unislam_git_commit, which core depends on.
set(_gen "${PROJECT_BINARY_DIR}/generated")
string(TOUPPER "${CMAKE_BUILD_TYPE}" _type)
# unislam_flags' options as the compiler gets them: its $<$<CXX_COMPILER_ID:X>:flags> entries
# resolved for this compiler (the only generator expressions in them).
get_target_property(_opts unislam_flags INTERFACE_COMPILE_OPTIONS)
set(_resolved "")
foreach(_o IN LISTS _opts)
  if(_o MATCHES "^\\$<\\$<CXX_COMPILER_ID:([^>]*)>:(.*)>$")
    if(CMAKE_MATCH_1 STREQUAL CMAKE_CXX_COMPILER_ID)
      list(APPEND _resolved "${CMAKE_MATCH_2}")
    endif()
  else()
    list(APPEND _resolved "${_o}")
  endif()
endforeach()
list(JOIN _resolved " " _resolved)
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_type}} ${_resolved}" _flags)
string(REGEX REPLACE " +" " " _flags "${_flags}")
if(UNISLAM_NATIVE)
  set(_native true)
else()
  set(_native false)
endif()
set(_compiler "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
# configure_file rewrites the file only when its text changes.
configure_file("${PROJECT_SOURCE_DIR}/cmake/build_config.cpp.in" "${_gen}/build_config.cpp" @ONLY)
set(_commit_args -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${_gen}/git_commit.cpp
    -P ${PROJECT_SOURCE_DIR}/cmake/write_git_commit.cmake)
file(MAKE_DIRECTORY "${_gen}")
execute_process(COMMAND ${CMAKE_COMMAND} ${_commit_args})
add_custom_target(unislam_git_commit COMMAND ${CMAKE_COMMAND} ${_commit_args}
                  BYPRODUCTS "${_gen}/git_commit.cpp" COMMENT "git describe for stats.json" VERBATIM)
set(UNISLAM_BUILD_INFO_SOURCES "${_gen}/build_config.cpp" "${_gen}/git_commit.cpp")
