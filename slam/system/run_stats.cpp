// The run statistics' JSON codec (see run_stats.h). nlohmann::json keeps an object's keys
// sorted, so the files' key order is alphabetical whatever order the keys are set in here.
#include "slam/system/run_stats.h"

#include <concepts>
#include <type_traits>
#include <utility>

#include "core/fileutil.h"
#include "slam/system/json_reader.h"

namespace unislam {
using namespace json_reader;  // NOLINT: the reader's vocabulary throughout this file

namespace {

// --- the field lists ----------------------------------------------------------------------------
// One visit() per record lists its keys once, each with the member of the same name; the writer
// and the reader below are its two visitors, so a key is named in one place. `S` is the record,
// const for the writer. A visitor takes
//   v(key, member)                  a key every file has (an std::optional member: a key written
//                                   only when the member is set);
//   v(key, member, kLater)          a key files written before it lack: it reads as the default;
//   v(key, member, absent_reads_as(other))  the same, reading as the member `other` (visited
//                                   before);
//   v(key, member, kOnlyWhenSet)    written only when true or non-empty; present otherwise is an
//                                   error;
//   v.later_group(f)                keys added together (f(v) lists them): a file has all of them
//                                   or, written before them, none, which reads as the defaults;
//   v.object(key, f)                a nested object whose keys f(v) lists.
// The reader takes the keys in this order, so a key read as another's fallback comes after it.

// Files written before the key lack it: the member keeps its default.
struct Later {};
constexpr Later kLater;
// Files written before the key lack it: the member reads as *value.
template <class T>
struct LaterAs {
  const T* value;
};
template <class T>
LaterAs<T> absent_reads_as(const T& value) {
  return {&value};
}
// Written only when not the default (true, a non-empty string).
struct OnlyWhenSet {};
constexpr OnlyWhenSet kOnlyWhenSet;

template <class S, class R>
concept Record = std::same_as<std::remove_const_t<S>, R>;

template <Record<MappingEvent> S, class V>
void visit(S& e, V& v) {
  v("type", e.type);
  v("iterations", e.iterations);
  v("ms", e.ms);
  v("first_loss", e.first_loss);
  v("last_loss", e.last_loss);
  if (e.type == MappingEventType::kInit) return;  // no window
  v("keyframes", e.keyframes);
  v("poses_optimized", e.poses_optimized);
}

template <Record<IcpStats> S, class V>
void visit(S& c, V& v) {
  v("valid", c.valid);
  v("iterations", c.iterations);
  v("inlier_fraction", c.inlier_fraction);
  v("rmse_m", c.rmse_m);
  v("shift_m", c.shift_m);
  v("shift_deg", c.shift_deg);
  v("loss", c.loss);
  v("velocity_loss", c.velocity_loss);
}

template <Record<TrackingStats> S, class V>
void visit(S& t, V& v) {
  v("iterations", t.iterations);
  v("handling", t.handling, kOnlyWhenSet);
  if (!t.handling.empty()) return;  // not optimised: nothing else is written
  v("first_loss", t.first_loss);
  v("best_loss", t.best_loss);
  v("rays", t.rays);
  v("ms", t.ms);
  v("extra_iterations", t.extra_iterations, kLater);  // since uncertain frames get extra iterations
  v("masked_fraction", t.masked_fraction, kLater);    // since the masked fraction is recorded
  // The per-frame diagnosis of hard frames (docs/slam.md).
  v.later_group([&](auto& g) {
    g("start", t.start);
    g("last_loss", t.last_loss);
    g("converged", t.converged);
    g("escalation", t.escalation);
    g("pose_change_m", t.pose_change_m);
    g("pose_change_deg", t.pose_change_deg);
    g("unmapped_fraction", t.unmapped_fraction);
    g("median_depth_residual_m", t.median_depth_residual_m);
    g("recovery", t.recovery);
    g("icp", t.icp);
  });
}

template <Record<RetrackingStats> S, class V>
void visit(S& t, V& v) {
  v("iterations", t.iterations);
  v("first_loss", t.first_loss);
  v("best_loss", t.best_loss);
  v("ms", t.ms);
  v("extra_iterations", t.extra_iterations, kLater);  // as in TrackingStats
}

template <Record<FrameStats> S, class V>
void visit(S& f, V& v) {
  v("frame", f.frame);
  v("timestamp", f.timestamp);
  v("ms", f.ms);
  v("valid_depth_fraction", f.valid_depth_fraction);
  v("error", f.error);
  v("handling", f.handling);
  v("tracking", f.tracking);
  v("uncertainty", f.uncertainty);
  v("retracking", f.retracking);
  v("uncertainty_at_tracking", f.uncertainty_at_tracking);
  v("lead_frames", f.lead_frames);
  v("covisibility_best", f.covisibility_best);
  v("cooled_down", f.cooled_down);
  v("periodic_replaced", f.periodic_replaced, kOnlyWhenSet);
  v("mapped_for_unmapped_space", f.mapped_for_unmapped_space, kOnlyWhenSet);
  v("moving_pixel_fraction", f.moving_pixel_fraction);
  v("events", f.events);
  v("keyframes", f.keyframes);
  v("field_beta", f.field_beta);
}

template <Record<RunTotals> S, class V>
void visit(S& t, V& v) {
  v("tracking_s", t.tracking_s);
  v("mapping_s", t.mapping_s);
  v("tracking_iterations", t.tracking_iterations);
  v("mapping_iterations", t.mapping_iterations);
  v("local_ba", t.local_ba);
  v("llco", t.llco);
  v("global_ba", t.global_ba);
  v("failed_frames", t.failed_frames);
  v("no_depth_frames", t.no_depth_frames);
  v("elapsed_s", t.elapsed_s);
  // Since the threaded loop re-tracks frames.
  v("retracking_s", t.retracking_s, kLater);
  v("retracking_iterations", t.retracking_iterations, kLater);
  // Since the checkpoints' time is counted.
  v("checkpoint_s", t.checkpoint_s, kLater);
  v("checkpoint_write_s", t.checkpoint_write_s, kLater);
  // Since the mapping schedule has bounds (cooldowns, replacement).
  v("local_ba_triggers", t.local_ba_triggers, kLater);
  v("llco_triggers", t.llco_triggers, kLater);
  v("cooled_down", t.cooled_down, kLater);
  v("periodic_replaced", t.periodic_replaced, kLater);
  v("max_mapping_iterations_per_frame", t.max_mapping_iterations_per_frame, kLater);
  // Since uncertain frames can get extra tracking iterations.
  v("tracking_extra_iterations", t.tracking_extra_iterations, kLater);
  // Since steps on a non-finite loss or gradient are skipped.
  v("skipped_nonfinite_tracking_steps", t.skipped_nonfinite_tracking_steps, kLater);
  v("skipped_nonfinite_mapping_steps", t.skipped_nonfinite_mapping_steps, kLater);
  v("skipped_nonfinite_retracking_steps", t.skipped_nonfinite_retracking_steps, kLater);
  // Since global_ba counts only the periodic mappings that were global BA; before, global_ba
  // counted every periodic mapping, which is therefore the count. (A checkpoint of a strategy
  // without global BA corrects global_ba itself: checkpoint.cpp.)
  v("periodic_mappings", t.periodic_mappings, absent_reads_as(t.global_ba));
  // Since the hard-frame handling (docs/slam.md).
  v("icp_starts", t.icp_starts, kLater);
  v("escalated_frames", t.escalated_frames, kLater);
  v("recovered_frames", t.recovered_frames, kLater);
  v("unrecovered_frames", t.unrecovered_frames, kLater);
  v("unmapped_mappings", t.unmapped_mappings, kLater);
}

template <Record<RunSummary> S, class V>
void visit(S& s, V& v) {
  v("loop_s", s.loop_s);
  v("frames", s.frames);
  v("fps", s.fps);
  v("fps_with_outputs", s.fps_with_outputs);
  v("total_minutes", s.total_minutes);
  v("tracking_ms_per_iteration", s.tracking_ms_per_iteration);
  v("mapping_ms_per_iteration", s.mapping_ms_per_iteration);
  v("tracking_iterations_per_frame", s.tracking_iterations_per_frame);
  v("mapping_iterations_per_frame", s.mapping_iterations_per_frame);
  v("parameter_count", s.parameter_count);
  v("keyframes", s.keyframes);
  v("keyframe_bytes", s.keyframe_bytes);
  v("peak_memory_bytes", s.peak_memory_bytes);
  v("mesh_s", s.mesh_s);
  v("skipped_nonfinite_steps", s.skipped_nonfinite_steps, kLater);  // as in RunTotals
}

template <Record<DatasetStats> S, class V>
void visit(S& d, V& v) {
  v("type", d.type);
  v("root", d.root);
  v("frames", d.frames);
  v("width", d.width);
  v("height", d.height);
}

template <Record<RunProvenance> S, class V>
void visit(S& p, V& v) {
  v("git_commit", p.git_commit);
  v("compiler", p.compiler);
  v("build_type", p.build_type);
  v("cxx_flags", p.cxx_flags);
  v("native", p.native);
  v("avx2", p.avx2);
  v("avx512", p.avx512);
  v("cpu_model", p.cpu_model);
}

template <Record<RunStats> S, class V>
void visit(S& s, V& v) {
  v("version", s.version);
  v("provenance", s.provenance);  // absent in files written before runs recorded their build and CPU
  v("dataset", s.dataset);
  v("preset", s.preset);
  v("label", s.label, absent_reads_as(s.preset));  // since runs have labels: before, the preset
  v("family", s.family);
  v("mode", s.mode);
  v("seed", s.seed);
  v("threads", s.threads);
  v("frames", s.frames);
  v.object("totals", [&](auto& t) {  // the run's totals and what its end adds, in one object
    visit(s.totals, t);
    visit(s.summary, t);
  });
}

template <class T>
constexpr bool kIsRecord =
    std::is_same_v<T, MappingEvent> || std::is_same_v<T, IcpStats> || std::is_same_v<T, TrackingStats> ||
    std::is_same_v<T, RetrackingStats> || std::is_same_v<T, FrameStats> || std::is_same_v<T, RunTotals> ||
    std::is_same_v<T, RunSummary> || std::is_same_v<T, DatasetStats> || std::is_same_v<T, RunProvenance> ||
    std::is_same_v<T, RunStats>;

template <class T>
constexpr bool kIsVector = false;
template <class T>
constexpr bool kIsVector<std::vector<T>> = true;

// --- the writer -------------------------------------------------------------------------------

template <class T>
json to_value(const T& m);

class Writer {
 public:
  explicit Writer(json* o) : o_(*o) {}
  template <class T>
  void operator()(const char* key, const T& m) {
    o_[key] = to_value(m);
  }
  template <class T>
  void operator()(const char* key, const std::optional<T>& m) {
    if (m) o_[key] = to_value(*m);
  }
  template <class T>
  void operator()(const char* key, const T& m, Later) {
    (*this)(key, m);
  }
  template <class T>
  void operator()(const char* key, const T& m, LaterAs<T>) {
    (*this)(key, m);
  }
  template <class T>
  void operator()(const char* key, const T& m, OnlyWhenSet) {
    if (m != T{}) (*this)(key, m);
  }
  template <class F>
  void later_group(F&& f) {
    f(*this);
  }
  template <class F>
  void object(const char* key, F&& f) {
    json sub = json::object();
    Writer w(&sub);
    f(w);
    o_[key] = std::move(sub);
  }

 private:
  json& o_;
};

template <class T>
json to_value(const T& m) {
  if constexpr (std::is_same_v<T, MappingEventType>) {
    return mapping_event_name(m);
  } else if constexpr (kIsVector<T>) {
    json a = json::array();
    for (const auto& e : m) a.push_back(to_value(e));
    return a;
  } else if constexpr (kIsRecord<T>) {
    json o = json::object();
    Writer w(&o);
    visit(m, w);
    return o;
  } else {
    static_assert(std::is_arithmetic_v<T> || std::is_same_v<T, std::string>, "a type the codec does not know");
    return m;
  }
}

// --- the reader -------------------------------------------------------------------------------

template <class T>
void read_value(const json& j, const std::string& path, T* out);

// Whether an object has any of the keys a field list names (later_group).
class KeyProbe {
 public:
  explicit KeyProbe(const json& j) : j_(j) {}
  template <class... A>
  void operator()(const char* key, A&&...) {
    any |= j_.contains(key);
  }
  template <class F>
  void object(const char* key, F&&) {
    any |= j_.contains(key);
  }
  bool any = false;

 private:
  const json& j_;
};

class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), r_(j, std::move(path)) {}
  template <class T>
  void operator()(const char* key, T& m) {
    read_value(r_.at(key), r_.path(key), &m);
  }
  template <class T>
  void operator()(const char* key, std::optional<T>& m) {
    if (const json* p = r_.find(key)) read_value(*p, r_.path(key), &m.emplace());
  }
  template <class T>
  void operator()(const char* key, T& m, Later) {
    if (const json* p = r_.find(key)) read_value(*p, r_.path(key), &m);
  }
  template <class T>
  void operator()(const char* key, T& m, LaterAs<T> absent) {
    if (const json* p = r_.find(key))
      read_value(*p, r_.path(key), &m);
    else
      m = *absent.value;
  }
  template <class T>
  void operator()(const char* key, T& m, OnlyWhenSet) {
    const json* p = r_.find(key);
    if (!p) return;
    read_value(*p, r_.path(key), &m);
    if (m == T{}) fail(r_.path(key), std::is_same_v<T, bool> ? "written only when true" : "empty");
  }
  template <class F>
  void later_group(F&& f) {
    KeyProbe probe(j_);
    f(probe);
    if (probe.any) f(*this);
  }
  template <class F>
  void object(const char* key, F&& f) {
    Reader sub(r_.at(key), r_.path(key));
    f(sub);
    sub.done();
  }
  void done() const { r_.done(); }

 private:
  const json& j_;
  ObjectReader r_;
};

template <class T>
void read_value(const json& j, const std::string& path, T* out) {
  if constexpr (std::is_same_v<T, double>) {
    *out = as_double(j, path);
  } else if constexpr (std::is_same_v<T, int64_t>) {
    *out = as_int(j, path);
  } else if constexpr (std::is_same_v<T, int>) {
    *out = as_int32(j, path);
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    *out = as_uint(j, path);
  } else if constexpr (std::is_same_v<T, std::string>) {
    *out = as_string(j, path);
  } else if constexpr (std::is_same_v<T, bool>) {
    *out = as_bool(j, path);
  } else if constexpr (std::is_same_v<T, MappingEventType>) {
    const std::string name = as_string(j, path);
    const auto type = mapping_event_from_name(name);
    if (!type) fail(path, "unknown mapping event '" + name + "'");
    *out = *type;
  } else if constexpr (kIsVector<T>) {
    as_array(j, path);
    out->clear();
    out->reserve(j.size());
    for (size_t i = 0; i < j.size(); ++i) read_value(j[i], element(path, i), &out->emplace_back());
  } else {
    static_assert(kIsRecord<T>, "a type the codec does not know");
    Reader r(j, path);
    visit(*out, r);
    r.done();
  }
}

// A record read from `j` at `path` ("" at the top level).
template <class T>
T read_record(const json& j, const std::string& path) {
  T out;
  read_value(j, path, &out);
  return out;
}

}  // namespace

const char* mapping_event_name(MappingEventType t) {
  switch (t) {
    case MappingEventType::kInit: return "init";
    case MappingEventType::kLocalBa: return "local_ba";
    case MappingEventType::kLlco: return "llco";
    case MappingEventType::kGlobalBa: return "global_ba";
    case MappingEventType::kLocalMapping: return "local_mapping";
    case MappingEventType::kMapping: return "mapping";
  }
  return "?";
}

std::optional<MappingEventType> mapping_event_from_name(const std::string& name) {
  for (MappingEventType t : {MappingEventType::kInit, MappingEventType::kLocalBa, MappingEventType::kLlco,
                             MappingEventType::kGlobalBa, MappingEventType::kLocalMapping, MappingEventType::kMapping})
    if (name == mapping_event_name(t)) return t;
  return std::nullopt;
}

bool is_periodic_mapping(MappingEventType t) {
  return t == MappingEventType::kGlobalBa || t == MappingEventType::kLocalMapping || t == MappingEventType::kMapping;
}

RunSummary summarize(const RunTotals& t, uint64_t frames, double loop_s) {
  RunSummary s;
  const double elapsed = t.elapsed_s;
  s.loop_s = loop_s;
  s.frames = frames;
  s.fps = loop_s > 0 ? frames / loop_s : 0.0;
  s.fps_with_outputs = elapsed > 0 ? frames / elapsed : 0.0;
  s.total_minutes = elapsed / 60.0;
  s.tracking_ms_per_iteration = t.tracking_iterations ? 1e3 * t.tracking_s / t.tracking_iterations : 0.0;
  s.mapping_ms_per_iteration = t.mapping_iterations ? 1e3 * t.mapping_s / t.mapping_iterations : 0.0;
  s.tracking_iterations_per_frame = frames > 1 ? static_cast<double>(t.tracking_iterations) / (frames - 1) : 0.0;
  s.mapping_iterations_per_frame = static_cast<double>(t.mapping_iterations) / frames;
  s.skipped_nonfinite_steps =
      t.skipped_nonfinite_tracking_steps + t.skipped_nonfinite_mapping_steps + t.skipped_nonfinite_retracking_steps;
  return s;
}

json to_json(const FrameStats& f) { return to_value(f); }

Status from_json(const json& j, FrameStats* out) {
  return decode([&] { *out = read_record<FrameStats>(j, ""); });
}

json to_json(const std::vector<FrameStats>& frames) { return to_value(frames); }

Status from_json(const json& j, std::vector<FrameStats>* out) {
  return decode([&] { *out = read_record<std::vector<FrameStats>>(j, "frames"); });
}

json to_json(const RunTotals& t) { return to_value(t); }

Status from_json(const json& j, RunTotals* out) {
  return decode([&] { *out = read_record<RunTotals>(j, "totals"); });
}

json to_json(const RunStats& s) { return to_value(s); }

Status from_json(const json& j, RunStats* out) {
  return decode([&] { *out = read_record<RunStats>(j, ""); });
}

Status write_run_stats(const std::string& path, const RunStats& s) {
  return write_file_atomic(path, to_json(s).dump(1) + "\n");
}

Result<RunStats> read_run_stats(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  auto j = parse_json(path, *text);
  if (!j) return j.status();
  RunStats s;
  const Status st = from_json(*j, &s);
  if (!st) return error_at(path, st.message());
  return s;
}

}  // namespace unislam
