# The command line's conventions through the built tool (apps/unislam/main.cpp): exit codes,
# one error prefix, unknown subcommands and options named, global options after the subcommand.
unislam_add_test(test_apps_cli SOURCES test_cli.cpp DEPS unislam_core)
target_compile_definitions(test_apps_cli PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_apps_cli unislam)
