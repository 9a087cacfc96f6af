# Helpers shared by every test (header-only, included as "tests/support/<name>.h"):
#   temp_dir.h        TempDir (a fresh folder per test, removed afterwards) and Contains
#   gradient_check.h  central finite differences against analytic gradients and Jacobians
#   json_assert.h     parse JSON, then check values by JSON pointer
#   run_tool.h        run the built tool (UNISLAM_BIN) and capture exit status, stdout, stderr
#   analytic_room.h   a box room traced exactly into RGB-D frames, and a field fitted to them
#                     (tracking and mapping tests; needs the slam libraries)
#   room_sequence.h   that room at any scripted camera path as a FrameSource (end-to-end tests
#                     of the SLAM strategy; needs unislam_datasets)
# unislam_add_test links it into every test; test_support tests the helpers themselves.
add_library(unislam_test_support INTERFACE)
target_include_directories(unislam_test_support INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(unislam_test_support INTERFACE GTest::gtest nlohmann_json::nlohmann_json)
unislam_add_test(test_support SOURCES test_support.cpp)
