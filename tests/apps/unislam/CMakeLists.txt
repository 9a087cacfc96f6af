# The command line's conventions through the built tool (apps/unislam/main.cpp): exit codes,
# one error prefix, unknown subcommands and options named, global options after the subcommand,
# former option names, --json, progress lines without a terminal, a threaded-mode fault; and
# apps/unislam/commands.cpp's top-level error mapping called directly.
unislam_add_test(test_apps_cli SOURCES test_cli.cpp ${PROJECT_SOURCE_DIR}/apps/unislam/commands.cpp
                 DEPS unislam_core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(test_apps_cli PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_apps_cli unislam)
