// Checkpoint files (slam/system/checkpoint.h): state.json, the field file and the keyframes
// file (input parts 0-2, cut at fuzz_support.h's separator; missing parts are missing files),
// read as `run --resume` reads them: read_checkpoint on state.json (with both readings of old
// global-BA totals), then read_checkpoint_data on the two data files into a field with a layout,
// as a run's is. The data files are read whatever state.json said, because a mutated state.json
// rarely keeps its checksum: they are named as a checkpoint names them, the keyframes checksum
// is that of part 2, and the field file's payload size and FNV-1a checksum are set to those of
// its bytes (magic, version and scalar size stay as the input has them), so that the mutations
// reach the parsers behind the checksums. A field that loads must save and load back to the
// same bytes, and keyframes that read must serialise and read back to the same bytes.
#include <cstring>

#include "core/fileutil.h"
#include "core/log.h"
#include "fuzz/fuzz_support.h"
#include "slam/system/checkpoint.h"

namespace {
using namespace unislam;

// The field file's header (slam/field/scene_field.cpp): magic (8), version (4), scalar size (4),
// payload size (8), FNV-1a of the payload (8).
constexpr size_t kFieldHeader = 32;

uint64_t fnv1a(const char* p, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 1099511628211ull;
  }
  return h;
}

// The input's field file with the payload size and checksum that its bytes have.
std::string with_field_checksum(std::string f) {
  if (f.size() < kFieldHeader) return f;
  const uint64_t size = f.size() - kFieldHeader;
  const uint64_t sum = fnv1a(f.data() + kFieldHeader, size);
  std::memcpy(f.data() + 16, &size, 8);
  std::memcpy(f.data() + 24, &sum, 8);
  return f;
}

// What a run's field looks like before --resume loads into it: a layout (hash encodings,
// decoupled, the defaults), kept small so that building it per input is cheap.
const field::SceneField<float>& run_field() {
  static const field::SceneField<float> f = [] {
    field::SceneFieldConfig c;
    c.levels = 1;
    c.base_resolution = 2;
    c.voxel_m = 1;
    c.log2_table_geometry = 10;
    c.log2_table_appearance = 10;
    c.hidden_width = 2;
    c.hidden_layers = 0;
    return field::SceneField<float>(c, 0);
  }();
  return f;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  const auto parts = fuzz::split_files(fuzz::as_string(data, size));
  const std::string dir = s.file("checkpoint");
  detail::Checkpoint files;
  files.field_file = "field_000004.bin";
  files.keyframes_file = "keyframes_000004.bin";
  s.write("checkpoint/state.json", parts[0]);
  if (parts.size() > 1) s.write("checkpoint/" + files.field_file, with_field_checksum(parts[1]));
  if (parts.size() > 2) {
    s.write("checkpoint/" + files.keyframes_file, parts[2]);
    files.keyframes_sha256 = sha256_hex(parts[2]);
  }
  for (bool global_ba : {true, false}) (void)detail::read_checkpoint(dir, global_ba);

  field::SceneField<float> f = run_field();
  field::FieldOptimizer<float> opt(f, field::FieldOptimizerConfig{});
  KeyframeDatabase kfs;
  if (detail::read_checkpoint_data(dir, files, &f, &opt, &kfs).ok()) {
    // What loaded saves, and the saved file loads to the same state.
    const std::string payload = field::field_state_payload(f, &opt);
    const std::string again = s.file("again.bin");
    if (!field::write_field_state_payload(again, payload, sizeof(float)).ok()) std::abort();
    field::SceneField<float> g = run_field();
    field::FieldOptimizer<float> gopt(g, field::FieldOptimizerConfig{});
    if (!field::load_field_state(again, &g, &gopt).ok() || field::field_state_payload(g, &gopt) != payload)
      std::abort();
  }
  // The keyframes file on its own too: read_checkpoint_data stops at a field file that fails.
  if (parts.size() > 2) {
    KeyframeDatabase k;
    if (k.deserialize(parts[2], "keyframes.bin").ok()) {
      const std::string bytes = k.serialize();
      KeyframeDatabase back;
      if (!back.deserialize(bytes, "again.bin").ok() || back.serialize() != bytes) std::abort();
    }
  }
  return 0;
}
