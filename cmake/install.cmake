# `cmake --install`: the unislam tool, every library made by unislam_add_library, their headers
# under include/unislam/<folder>/, and a CMake package (the config file from
# cmake/unislamConfig.cmake.in, its version file and the exported targets unislam::<library>) so that find_package(unislam) works. The build's own
# flags stay out of the exported targets (cmake/unislam.cmake); docs/architecture.md, "Using the
# installed library", shows a consumer.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(UNISLAM_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/unislam")
get_property(unislam_libraries GLOBAL PROPERTY UNISLAM_LIBRARIES)
get_property(unislam_header_folders GLOBAL PROPERTY UNISLAM_HEADER_FOLDERS)
list(REMOVE_DUPLICATES unislam_header_folders)

# Eigen's alignment of fixed-size types (Matrix4d, Isometry3d = SE3d) follows the SIMD flags:
# 64 bytes under -march=native on an AVX-512 machine, 16 without. A consumer built without those
# flags would lay out Trajectory, SE3d and every struct holding them differently from the
# libraries (an ABI break, not a warning), so the installed targets pin Eigen's alignment to the
# libraries' value instead of passing on -march=native. Eigen's rule: 64 with AVX-512F, 32 with
# AVX, else 16; read from the compiler's predefined macros under the build's flags.
set(unislam_simd_flags "")
if(UNISLAM_NATIVE)
  set(unislam_simd_flags -march=native)
endif()
execute_process(COMMAND ${CMAKE_CXX_COMPILER} ${unislam_simd_flags} -dM -E -x c++ /dev/null
                OUTPUT_VARIABLE unislam_predefined RESULT_VARIABLE unislam_predefined_rc ERROR_QUIET)
if(NOT unislam_predefined_rc EQUAL 0)
  message(FATAL_ERROR "cannot read the compiler's predefined macros (${CMAKE_CXX_COMPILER} -dM -E) to pin "
                      "Eigen's alignment for the installed targets")
endif()
if(unislam_predefined MATCHES "#define __AVX512F__ ")
  set(UNISLAM_EIGEN_ALIGN_BYTES 64)
elseif(unislam_predefined MATCHES "#define __AVX__ ")
  set(UNISLAM_EIGEN_ALIGN_BYTES 32)
else()
  set(UNISLAM_EIGEN_ALIGN_BYTES 16)
endif()
# On unislam_core, which every library links publicly.
target_compile_definitions(unislam_core INTERFACE
                           $<INSTALL_INTERFACE:EIGEN_MAX_ALIGN_BYTES=${UNISLAM_EIGEN_ALIGN_BYTES}>
                           $<INSTALL_INTERFACE:EIGEN_MAX_STATIC_ALIGN_BYTES=${UNISLAM_EIGEN_ALIGN_BYTES}>)

install(TARGETS unislam RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(TARGETS ${unislam_libraries} EXPORT unislamTargets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
foreach(folder IN LISTS unislam_header_folders)
  file(GLOB headers "${PROJECT_SOURCE_DIR}/${folder}/*.h")
  install(FILES ${headers} DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/unislam/${folder}")
endforeach()

install(EXPORT unislamTargets NAMESPACE unislam:: DESTINATION "${UNISLAM_INSTALL_CMAKEDIR}")
configure_package_config_file(cmake/unislamConfig.cmake.in "${PROJECT_BINARY_DIR}/unislamConfig.cmake"
                              INSTALL_DESTINATION "${UNISLAM_INSTALL_CMAKEDIR}")
# 0.x: a minor version may change the API.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/unislamConfigVersion.cmake"
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/unislamConfig.cmake" "${PROJECT_BINARY_DIR}/unislamConfigVersion.cmake"
        DESTINATION "${UNISLAM_INSTALL_CMAKEDIR}")
