// Result tables like the paper's: rows are methods or configurations, columns scenes (plus the
// average) or metrics. Repeated runs of one cell are aggregated by their median, with the run
// count and min-max kept (the paper reports the median of 5 runs); the best value of each
// column is marked. Writers: Markdown, LaTeX (booktabs), HTML, CSV and JSON.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace unislam {

struct TableColumn {
  std::string name;
  bool lower_is_better = true;
  int decimals = 2;
};

struct CellStats {
  int count = 0;
  double median = 0, min = 0, max = 0;
};

// Median of the values (mean of the middle two for an even count); nullopt when empty.
std::optional<CellStats> aggregate_runs(std::vector<double> values);

struct TableRow {
  std::string label;
  bool reference = false;      // published numbers (e.g. the paper's), shown in italics
  std::vector<std::vector<double>> runs;  // per column: every run's value (empty = no value)
};

class ResultTable {
 public:
  // `average`: append an "Avg." column, the mean over columns of each row's medians (shown only
  // when every column has a value; it inherits the first column's direction and decimals).
  ResultTable(std::string id, std::string caption, std::vector<TableColumn> columns, bool average);

  // Adds a value (one run) for a row and column; the row (label and reference flag) is created
  // on first use.
  void add(const std::string& row, const std::string& column, double value, bool reference = false);
  // Sets a row's precomputed average (reference rows print the published average).
  void set_average(const std::string& row, double value);
  // Best values among the measured rows only: reference rows (published numbers on other data,
  // appended for comparison) are then never marked and never beat a measured row.
  void set_best_among_measured(bool on) { best_among_measured_ = on; }

  const std::string& id() const { return id_; }
  const std::string& caption() const { return caption_; }
  // Columns including Avg. when enabled.
  std::vector<TableColumn> columns() const;
  const std::vector<TableRow>& rows() const { return rows_; }
  // Aggregated cell (row r, column c, including the Avg. column last).
  std::optional<CellStats> cell(size_t r, size_t c) const;
  // True when cell (r, c) holds the best value of its column (ties all marked).
  bool is_best(size_t r, size_t c) const;

  std::string to_markdown() const;
  std::string to_latex() const;
  // A paragraph with the caption (class "caption") and a <table> (id "table-<id>", best values
  // bold), text escaped.
  std::string to_html() const;
  std::string to_csv() const;
  std::string to_json() const;  // one JSON object

 private:
  TableRow& row(const std::string& label, bool reference);
  std::string format(double v, int decimals) const;
  std::string id_, caption_;
  std::vector<TableColumn> columns_;
  bool average_;
  bool best_among_measured_ = false;
  std::vector<TableRow> rows_;
  std::vector<std::optional<double>> fixed_average_;
};

}  // namespace unislam
