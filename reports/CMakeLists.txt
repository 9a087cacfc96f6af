# reports: tables like the paper's from run directories and metrics files (depends on core only).
unislam_add_library(unislam_reports SOURCES table.cpp DEPS unislam_core PRIVATE_DEPS nlohmann_json::nlohmann_json)
