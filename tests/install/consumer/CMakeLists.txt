# A program outside the project using the installed library (tests/install/test_install.cpp
# configures it against a temporary prefix; docs/architecture.md shows the same).
cmake_minimum_required(VERSION 3.25)
project(unislam_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(unislam 0.1 REQUIRED)
add_executable(ate_self main.cpp)
target_link_libraries(ate_self PRIVATE unislam::unislam_eval)
