// `unislam synth`'s output folder rule and --json summary (datasets/synth/summary.h).
#include "datasets/synth/summary.h"

#include <nlohmann/json.hpp>

namespace unislam::synth {

OutputDirRule sequence_output_rule() {
  OutputDirRule r;
  r.holds = "a synthetic sequence";
  r.holds_none = "no synthetic sequence";
  r.markers = {"synth.json"};
  return r;
}

std::string summary_json(const std::string& out, const SequenceOptions& seq, const std::string& variant,
                         const std::string& format, const SequenceSummary& summary,
                         const std::optional<UnseenCount>& unseen) {
  nlohmann::ordered_json j;
  j["out"] = out;
  j["scene"] = seq.scene;
  j["variant"] = variant;
  j["format"] = format;
  j["frames"] = summary.frames;
  j["width"] = seq.width;
  j["height"] = seq.height;
  j["seed"] = seq.seed;
  j["triangles"] = summary.triangles;
  j["burst_begin"] = summary.burst_begin;
  j["burst_end"] = summary.burst_end;
  j["min_clearance_m"] = summary.min_clearance_m;
  if (unseen) {
    j["unseen_points"] = unseen->points;
    j["unseen_fraction"] = static_cast<double>(unseen->points) / static_cast<double>(unseen->samples);
  } else {
    j["unseen_points"] = nullptr;
    j["unseen_fraction"] = nullptr;
  }
  return j.dump();
}

}  // namespace unislam::synth
