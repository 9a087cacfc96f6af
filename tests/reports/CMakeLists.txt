unislam_add_test(test_reports_table SOURCES test_table.cpp test_run_report.cpp test_ablation_report.cpp DEPS unislam_reports nlohmann_json::nlohmann_json)
# test_run_report.cpp also runs `unislam report` (exit code and message on a bad metrics file).
target_compile_definitions(test_reports_table PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_reports_table unislam)
unislam_add_test(test_reports_pareto SOURCES test_pareto.cpp DEPS unislam_reports nlohmann_json::nlohmann_json)
# The same test also runs `unislam report --pareto` (exit codes, files).
target_compile_definitions(test_reports_pareto PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_reports_pareto unislam)
# The SVG plots of report.html, the page on fake run directories (also through `unislam report`),
# and the masked-fraction plot and picture frame of reports/mask_report.h.
unislam_add_test(test_reports_html SOURCES test_svg_plot.cpp test_html_report.cpp test_mask_report.cpp
                 DEPS unislam_reports unislam_eval nlohmann_json::nlohmann_json)
target_compile_definitions(test_reports_html PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_reports_html unislam)
