// ResultTable aggregation and writers.
#include "reports/table.h"

#include "reports/svg_plot.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace unislam {

std::optional<CellStats> aggregate_runs(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  CellStats s;
  s.count = static_cast<int>(values.size());
  const size_t n = values.size();
  s.median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  s.min = values.front();
  s.max = values.back();
  return s;
}

ResultTable::ResultTable(std::string id, std::string caption, std::vector<TableColumn> columns, bool average)
    : id_(std::move(id)), caption_(std::move(caption)), columns_(std::move(columns)), average_(average) {}

TableRow& ResultTable::row(const std::string& label, bool reference) {
  for (size_t i = 0; i < rows_.size(); ++i)
    if (rows_[i].label == label && rows_[i].reference == reference) return rows_[i];  // a paper row may share a label
  TableRow r;
  r.label = label;
  r.reference = reference;
  r.runs.resize(columns_.size());
  rows_.push_back(std::move(r));
  fixed_average_.push_back(std::nullopt);
  return rows_.back();
}

void ResultTable::add(const std::string& row_label, const std::string& column, double value, bool reference) {
  size_t c = 0;
  while (c < columns_.size() && columns_[c].name != column) ++c;
  if (c == columns_.size()) throw std::invalid_argument("table " + id_ + " has no column '" + column + "'");
  row(row_label, reference).runs[c].push_back(value);
}

void ResultTable::set_average(const std::string& row_label, double value) {
  const auto has = [&](const TableRow& r) { return r.label == row_label; };
  if (std::none_of(rows_.begin(), rows_.end(), has)) row(row_label, false);
  for (size_t i = 0; i < rows_.size(); ++i)
    if (rows_[i].label == row_label) fixed_average_[i] = value;
}

std::vector<TableColumn> ResultTable::columns() const {
  std::vector<TableColumn> c = columns_;
  if (average_ && !columns_.empty()) c.push_back({"Avg.", columns_[0].lower_is_better, columns_[0].decimals});
  return c;
}

std::optional<CellStats> ResultTable::cell(size_t r, size_t c) const {
  if (c < columns_.size()) return aggregate_runs(rows_[r].runs[c]);
  if (!average_ || c != columns_.size()) return std::nullopt;
  if (fixed_average_[r]) {
    CellStats s;
    s.count = 1;
    s.median = s.min = s.max = *fixed_average_[r];
    return s;
  }
  double sum = 0;
  for (size_t k = 0; k < columns_.size(); ++k) {
    auto s = aggregate_runs(rows_[r].runs[k]);
    if (!s) return std::nullopt;
    sum += s->median;
  }
  CellStats s;
  s.count = 1;
  s.median = s.min = s.max = sum / static_cast<double>(columns_.size());
  return s;
}

bool ResultTable::is_best(size_t r, size_t c) const {
  if (best_among_measured_ && rows_[r].reference) return false;
  const auto mine = cell(r, c);
  if (!mine) return false;
  const bool lower = columns()[c].lower_is_better;
  const int dec = columns()[c].decimals;
  // Compare at the printed precision, so that visually equal values tie.
  auto rounded = [&](double v) { return std::round(v * std::pow(10.0, dec)); };
  for (size_t k = 0; k < rows_.size(); ++k) {
    if (best_among_measured_ && rows_[k].reference) continue;
    const auto other = cell(k, c);
    if (!other) continue;
    if (lower ? rounded(other->median) < rounded(mine->median) : rounded(other->median) > rounded(mine->median))
      return false;
  }
  return true;
}

std::string ResultTable::format(double v, int decimals) const {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

namespace {
// Markdown control characters in labels (e.g. "iMAP*") are escaped.
std::string md_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '*' || ch == '_' || ch == '|' || ch == '`') o += '\\';
    o += ch;
  }
  return o;
}
}  // namespace

std::string ResultTable::to_markdown() const {
  const auto cols = columns();
  std::string out = "**" + caption_ + "**\n\n| |";
  for (const auto& c : cols) out += " " + c.name + (c.lower_is_better ? " ↓" : " ↑") + " |";
  out += "\n|---|";
  for (size_t c = 0; c < cols.size(); ++c) out += "---:|";
  out += "\n";
  for (size_t r = 0; r < rows_.size(); ++r) {
    out += "| " + (rows_[r].reference ? "*" + md_escape(rows_[r].label) + "* (paper)" : md_escape(rows_[r].label)) + " |";
    for (size_t c = 0; c < cols.size(); ++c) {
      const auto s = cell(r, c);
      if (!s) {
        out += " - |";
        continue;
      }
      std::string v = format(s->median, cols[c].decimals);
      if (is_best(r, c)) v = "**" + v + "**";
      if (s->count > 1)
        v += " <sub>[" + format(s->min, cols[c].decimals) + ", " + format(s->max, cols[c].decimals) + "] n=" +
             std::to_string(s->count) + "</sub>";
      out += " " + v + " |";
    }
    out += "\n";
  }
  return out;
}

namespace {
std::string latex_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '_' || ch == '%' || ch == '&' || ch == '#' || ch == '$') o += '\\';
    o += ch;
  }
  return o;
}
}  // namespace

std::string ResultTable::to_latex() const {
  const auto cols = columns();
  std::string out = "\\begin{table}[t]\n\\centering\n\\begin{tabular}{l" + std::string(cols.size(), 'c') + "}\n\\toprule\n";
  out += "Method";
  for (const auto& c : cols) out += " & " + latex_escape(c.name) + (c.lower_is_better ? " $\\downarrow$" : " $\\uparrow$");
  out += " \\\\\n\\midrule\n";
  for (size_t r = 0; r < rows_.size(); ++r) {
    out += rows_[r].reference ? "\\textit{" + latex_escape(rows_[r].label) + "}" : latex_escape(rows_[r].label);
    for (size_t c = 0; c < cols.size(); ++c) {
      const auto s = cell(r, c);
      std::string v = s ? format(s->median, cols[c].decimals) : "--";
      if (s && is_best(r, c)) v = "\\textbf{" + v + "}";
      if (s && s->count > 1)
        v += "\\,{\\scriptsize[" + format(s->min, cols[c].decimals) + ", " + format(s->max, cols[c].decimals) + "]}";
      out += " & " + v;
    }
    out += " \\\\\n";
  }
  out += "\\bottomrule\n\\end{tabular}\n\\caption{" + latex_escape(caption_) + "}\n\\label{tab:" + id_ +
         "}\n\\end{table}\n";
  return out;
}

std::string ResultTable::to_html() const {
  const auto cols = columns();
  // The caption as a paragraph before the table: a <caption> wraps at the table's width, which
  // for a one-column table is a narrow strip.
  std::string out = "<p class=\"caption\">" + svg::escape(caption_) + "</p>\n<table id=\"table-" +
                    svg::escape(id_) + "\">\n<thead><tr><th></th>";
  for (const auto& c : cols) out += "<th>" + svg::escape(c.name) + (c.lower_is_better ? " ↓" : " ↑") + "</th>";
  out += "</tr></thead>\n<tbody>\n";
  for (size_t r = 0; r < rows_.size(); ++r) {
    const std::string label = svg::escape(rows_[r].label);
    out += "<tr><th>" + (rows_[r].reference ? "<i>" + label + "</i> (paper)" : label) + "</th>";
    for (size_t c = 0; c < cols.size(); ++c) {
      const auto s = cell(r, c);
      if (!s) {
        out += "<td>-</td>";
        continue;
      }
      std::string v = format(s->median, cols[c].decimals);
      if (is_best(r, c)) v = "<b>" + v + "</b>";
      if (s->count > 1)
        v += " <sub>[" + format(s->min, cols[c].decimals) + ", " + format(s->max, cols[c].decimals) + "] n=" +
             std::to_string(s->count) + "</sub>";
      out += "<td>" + v + "</td>";
    }
    out += "</tr>\n";
  }
  return out + "</tbody>\n</table>\n";
}

std::string ResultTable::to_csv() const {
  const auto cols = columns();
  std::string out = "table,row,reference,column,median,min,max,count,best\n";
  for (size_t r = 0; r < rows_.size(); ++r)
    for (size_t c = 0; c < cols.size(); ++c) {
      const auto s = cell(r, c);
      if (!s) continue;
      char buf[256];
      std::snprintf(buf, sizeof(buf), "%.10g,%.10g,%.10g,%d,%d", s->median, s->min, s->max, s->count,
                    is_best(r, c) ? 1 : 0);
      auto quote = [](const std::string& x) {
        std::string q = "\"";
        for (char ch : x) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        return q + "\"";
      };
      out += quote(id_) + "," + quote(rows_[r].label) + "," + (rows_[r].reference ? "1" : "0") + "," +
             quote(cols[c].name) + "," + buf + "\n";
    }
  return out;
}

std::string ResultTable::to_json() const {
  using nlohmann::json;
  const auto cols = columns();
  json j;
  j["id"] = id_;
  j["caption"] = caption_;
  j["columns"] = json::array();
  for (const auto& c : cols) j["columns"].push_back({{"name", c.name}, {"lower_is_better", c.lower_is_better}});
  j["rows"] = json::array();
  for (size_t r = 0; r < rows_.size(); ++r) {
    json row = {{"label", rows_[r].label}, {"reference", rows_[r].reference}, {"cells", json::object()}};
    for (size_t c = 0; c < cols.size(); ++c) {
      const auto s = cell(r, c);
      if (!s) continue;
      row["cells"][cols[c].name] = {{"median", s->median}, {"min", s->min}, {"max", s->max},
                                    {"count", s->count}, {"best", is_best(r, c)}};
    }
    j["rows"].push_back(row);
  }
  return j.dump(1);
}

}  // namespace unislam
