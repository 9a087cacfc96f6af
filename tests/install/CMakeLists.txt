# cmake --install into a temporary prefix, then a consumer project outside the tree built
# against it with find_package(unislam): the package works and carries none of the build's
# flags (-march=native, warnings, EIGEN_DONT_PARALLELIZE).
unislam_add_test(test_install SOURCES test_install.cpp LABELS integration TIMEOUT 900)
target_compile_definitions(test_install PRIVATE UNISLAM_CMAKE="${CMAKE_COMMAND}"
                           UNISLAM_BUILD_DIR="${PROJECT_BINARY_DIR}"
                           UNISLAM_CONSUMER_DIR="${CMAKE_CURRENT_SOURCE_DIR}/consumer"
                           UNISLAM_GENERATOR="${CMAKE_GENERATOR}"
                           UNISLAM_CXX="${CMAKE_CXX_COMPILER}")
# cmake --install needs every installed target built; the tool depends on all the libraries.
add_dependencies(test_install unislam)
