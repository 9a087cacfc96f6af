# libFuzzer harnesses, one per parser (docs/fuzzing.md; ci/fuzz.sh builds and runs
# them). Configured only with UNISLAM_BUILD_FUZZERS=ON under clang, which also instruments the
# libraries (cmake/unislam.cmake). `cmake --build B --target fuzzers` builds the harnesses and
# only the libraries they link; fuzz_make_seeds writes the binary seeds of fuzz/corpus/.
add_custom_target(fuzzers)

# unislam_add_fuzzer(NAME DEPS lib ...): fuzz/<name>.cpp linked with libFuzzer's main.
function(unislam_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE unislam_flags ${ARG_DEPS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()

unislam_add_fuzzer(fuzz_ply DEPS unislam_core)
unislam_add_fuzzer(fuzz_trajectory DEPS unislam_core unislam_datasets)
unislam_add_fuzzer(fuzz_tum DEPS unislam_datasets)
unislam_add_fuzzer(fuzz_config DEPS unislam_core)
unislam_add_fuzzer(fuzz_cam_json DEPS unislam_datasets)
unislam_add_fuzzer(fuzz_bounds_json DEPS unislam_datasets)
unislam_add_fuzzer(fuzz_image DEPS unislam_core)
unislam_add_fuzzer(fuzz_exr DEPS unislam_core)
# The checkpoint readers live in unislam_system, so this harness builds the SLAM libraries too.
unislam_add_fuzzer(fuzz_checkpoint DEPS unislam_system)

add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE unislam_flags unislam_core unislam_system nlohmann_json::nlohmann_json)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR})
