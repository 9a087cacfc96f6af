// The paper's published numbers (reports/reference/*.json, embedded at build time) as tables
// that a report can include, marked as reported by the paper on different data and hardware.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"
#include "reports/table.h"

namespace unislam {

// Names of the embedded reference sets ("replica").
std::vector<std::string> reference_sets();
// The raw JSON of a set.
Result<std::string> reference_json(const std::string& name);
// Tables of a set: tracking ATE, each reconstruction and rendering metric per scene, runtime.
Result<std::vector<ResultTable>> reference_tables(const std::string& name);

}  // namespace unislam
