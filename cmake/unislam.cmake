# Helpers shared by every folder: one library per folder, tests and benchmarks with the same flags.

add_library(unislam_flags INTERFACE)
target_compile_options(unislam_flags INTERFACE -Wall -Wextra -Wpedantic
                       # GCC 12 false positive on std::string operator+= at -O3 (GCC PR 105329).
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(UNISLAM_WERROR)
  target_compile_options(unislam_flags INTERFACE -Werror)
endif()
if(UNISLAM_NATIVE)
  target_compile_options(unislam_flags INTERFACE -march=native
                         # GCC 12 warns inside its own avx512fintrin.h when Eigen uses AVX-512:
                         # _mm512_undefined_* return an uninitialised register by design
                         # ("'__Y' is used uninitialized", e.g. in tests/core/test_se3.cpp).
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> -Wno-uninitialized)
endif()
if(UNISLAM_SANITIZE)
  target_compile_options(unislam_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=undefined)
  target_link_options(unislam_flags INTERFACE -fsanitize=address,undefined)
endif()
# ThreadSanitizer (ci/tsan.sh): its runtime cannot share a process with ASan's, hence its own
# option and build folder.
if(UNISLAM_TSAN)
  if(UNISLAM_SANITIZE OR UNISLAM_BUILD_FUZZERS)
    message(FATAL_ERROR "UNISLAM_TSAN cannot be combined with UNISLAM_SANITIZE or UNISLAM_BUILD_FUZZERS "
                        "(ThreadSanitizer and AddressSanitizer do not link together): use a separate build folder")
  endif()
  target_compile_options(unislam_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(unislam_flags INTERFACE -fsanitize=thread)
endif()
# libFuzzer harnesses (fuzz/, ci/fuzz.sh): every library they link is instrumented for coverage
# and built with ASan + UBSan; only the harness executables link libFuzzer's main
# (-fsanitize=fuzzer, fuzz/CMakeLists.txt). Any UB report aborts, so the fuzzer records it.
if(UNISLAM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UNISLAM_BUILD_FUZZERS needs clang (libFuzzer), e.g. CXX=clang++-16 in a "
                        "separate build folder; the compiler is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  target_compile_options(unislam_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -g
                                                 -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(unislam_flags INTERFACE -fsanitize=address,undefined)
endif()
# Eigen must not spawn its own threads: one outer parallel loop (docs/performance.md).
target_compile_definitions(unislam_flags INTERFACE EIGEN_DONT_PARALLELIZE
                           UNISLAM_VERSION="${PROJECT_VERSION}")

# unislam_add_library(NAME SOURCES a.cpp ... DEPS lib ... [PRIVATE_DEPS lib ...])
# unislam_flags (warnings, -Werror, -march=native, sanitizers, EIGEN_DONT_PARALLELIZE) reaches
# whatever links the library inside this build only: the installed targets carry none of it
# (cmake/install.cmake, docs/architecture.md "Using the installed library"). Installed headers
# keep their paths under include/unislam, so the headers' own includes ("core/status.h") and a
# consumer's <unislam/core/status.h> both resolve.
function(unislam_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                             $<INSTALL_INTERFACE:include> $<INSTALL_INTERFACE:include/unislam>)
  target_link_libraries(${name} PUBLIC $<BUILD_INTERFACE:unislam_flags> ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  # For cmake/install.cmake: the library and the folder whose headers it owns.
  file(RELATIVE_PATH folder "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}")
  set_property(GLOBAL APPEND PROPERTY UNISLAM_LIBRARIES ${name})
  set_property(GLOBAL APPEND PROPERTY UNISLAM_HEADER_FOLDERS ${folder})
endfunction()

# unislam_add_test(NAME SOURCES a.cpp ... DEPS lib ... [LABELS l ...] [TIMEOUT s])
function(unislam_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE unislam_flags ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  if(TARGET unislam_test_support)  # tests/support: the shared test helpers
    target_link_libraries(${name} PRIVATE unislam_test_support)
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
                       ENVIRONMENT "UNISLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# unislam_add_benchmark(NAME SOURCES a.cpp ... DEPS lib ...)
function(unislam_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE unislam_flags ${ARG_DEPS} benchmark::benchmark
                        benchmark::benchmark_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
endfunction()
