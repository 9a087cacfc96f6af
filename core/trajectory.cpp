// Trajectory readers and writers.
#include "core/trajectory.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "core/fileutil.h"

namespace unislam {

bool parse_trajectory_format(const std::string& name, TrajectoryFormat* out) {
  if (name == "tum") *out = TrajectoryFormat::kTum;
  else if (name == "replica") *out = TrajectoryFormat::kReplica;
  else if (name == "kitti") *out = TrajectoryFormat::kKitti;
  else if (name == "euroc") *out = TrajectoryFormat::kEuroc;
  else return false;
  return true;
}

std::string to_string(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::kTum: return "tum";
    case TrajectoryFormat::kReplica: return "replica";
    case TrajectoryFormat::kKitti: return "kitti";
    case TrajectoryFormat::kEuroc: return "euroc";
  }
  return "?";
}

size_t Trajectory::count_non_finite() const {
  size_t n = 0;
  for (const auto& p : world_from_cam) n += is_finite(p) ? 0 : 1;
  return n;
}

int64_t Trajectory::stamp_ns(size_t i) const {
  if (timestamps_ns.size() == size()) return timestamps_ns[i];
  return std::llround(timestamps[i] * 1e9);
}

std::string ns_to_decimal_seconds(int64_t ns) {
  // Unsigned magnitude, so that INT64_MIN has one too.
  const bool negative = ns < 0;
  const uint64_t mag = negative ? 0 - static_cast<uint64_t>(ns) : static_cast<uint64_t>(ns);
  std::string out = (negative ? "-" : "") + std::to_string(mag / 1000000000u);
  uint64_t frac = mag % 1000000000u;
  if (frac == 0) return out;
  int digits = 9;
  while (frac % 10 == 0) {
    frac /= 10;
    --digits;
  }
  std::string f = std::to_string(frac);
  out += "." + std::string(static_cast<size_t>(digits) - f.size(), '0') + f;
  return out;
}

double ns_to_seconds(int64_t ns) {
  // The decimal text is exact, and from_chars rounds it once to the nearest double.
  const std::string text = ns_to_decimal_seconds(ns);
  double v = 0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

namespace {
bool is_space(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

std::string trimmed(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && is_space(s[a])) ++a;
  while (b > a && is_space(s[b - 1])) --b;
  return s.substr(a, b - a);
}

// The fields of a data line: split at commas when it holds one (CSV: every field trimmed, an
// empty field is an error saying which), else at runs of whitespace. "" or what is wrong.
std::string split_fields(const std::string& line, std::vector<std::string>* out) {
  out->clear();
  if (line.find(',') != std::string::npos) {
    size_t start = 0;
    while (true) {
      const size_t comma = line.find(',', start);
      out->push_back(trimmed(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
      if (out->back().empty())
        return "field " + std::to_string(out->size()) + " is empty (a comma-separated line needs a value "
               "between every two commas)";
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return "";
  }
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size()) break;
    size_t j = i;
    while (j < line.size() && !is_space(line[j])) ++j;
    out->push_back(line.substr(i, j - i));
    i = j;
  }
  return "";
}

// Parses doubles, accepting inf/-inf/nan as data. Returns false on a token that is not a number.
bool parse_numbers(const std::vector<std::string>& fields, std::vector<double>* out, std::string* bad) {
  out->clear();
  for (const std::string& tok : fields) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') {
      *bad = tok;
      return false;
    }
    out->push_back(v);
  }
  return true;
}

// A data line: not blank and not a '#' comment.
bool is_data_line(const std::string& line) {
  const size_t first = line.find_first_not_of(" \t\r");
  return first != std::string::npos && line[first] != '#';
}
}  // namespace

namespace {
std::string num_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}
}  // namespace

std::string check_pose_matrix(const Mat4d& m, bool check_last_row) {
  if (check_last_row) {
    const Eigen::RowVector4d expected(0, 0, 0, 1);
    if ((m.row(3) - expected).cwiseAbs().maxCoeff() > kPoseLastRowTolerance)
      return "the last row is '" + num_text(m(3, 0)) + " " + num_text(m(3, 1)) + " " + num_text(m(3, 2)) + " " +
             num_text(m(3, 3)) + "', expected '0 0 0 1' (a row-major camera-to-world matrix; is the file "
             "column-major?)";
  }
  const Mat3d r = m.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Mat3d::Identity()).cwiseAbs().maxCoeff();
  const double det = r.determinant();
  if (off > kPoseRotationTolerance || !(det > 0))
    return "the rotation block is not a rotation (max |R^T R - I| = " + num_text(off) + ", det R = " +
           num_text(det) + "; expected R^T R = I within " + num_text(kPoseRotationTolerance) +
           " and det R = 1: is the matrix scaled, mirrored or column-major?)";
  return "";
}

namespace {

constexpr size_t kEurocMinFields = 8;  // timestamp, position, quaternion; more columns are ignored

// One EuRoC row: integer nanoseconds, then px py pz qw qx qy qz, every value finite (a ground
// truth has no lost poses); the columns after them (velocity, biases) are not used but must be
// numbers too, so that a garbled line is never half read. "" or what is wrong.
std::string parse_euroc_row(const std::vector<std::string>& fields, int64_t* ns, SE3d* pose) {
  const std::string& t = fields[0];
  const auto res = std::from_chars(t.data(), t.data() + t.size(), *ns);
  if (res.ec == std::errc::result_out_of_range) return "timestamp '" + t + "' is out of the int64 range";
  if (res.ec != std::errc() || res.ptr != t.data() + t.size())
    return "expected an integer timestamp in nanoseconds in column 1, got '" + t + "'";
  double v[7];
  for (int k = 0; k < 7; ++k) {
    const std::string& tok = fields[static_cast<size_t>(k) + 1];
    char* end = nullptr;
    v[k] = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0')
      return "expected a number in column " + std::to_string(k + 2) + ", got '" + tok + "'";
    if (!std::isfinite(v[k]))
      return "expected a finite value in column " + std::to_string(k + 2) + ", got '" + tok + "'";
  }
  for (size_t k = kEurocMinFields; k < fields.size(); ++k) {
    char* end = nullptr;
    std::strtod(fields[k].c_str(), &end);
    if (end == fields[k].c_str() || *end != '\0')
      return "expected a number in column " + std::to_string(k + 1) + ", got '" + fields[k] + "'";
  }
  const double qn = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  if (!(qn > 1e-9)) return "quaternion has zero norm";
  *pose = se3_from_tum(v[0], v[1], v[2], /*qx=*/v[4], /*qy=*/v[5], /*qz=*/v[6], /*qw=*/v[3]);
  return "";
}

size_t values_per_line(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kTum: return 8;
    case TrajectoryFormat::kReplica: return 16;
    case TrajectoryFormat::kKitti: return 12;
    case TrajectoryFormat::kEuroc: return kEurocMinFields;
  }
  return 0;
}

}  // namespace

Result<Trajectory> parse_trajectory(const std::string& text, TrajectoryFormat format,
                                    const std::string& path) {
  Trajectory traj;
  const bool euroc = format == TrajectoryFormat::kEuroc;
  traj.has_timestamps = format == TrajectoryFormat::kTum || euroc;
  const size_t expected = values_per_line(format);
  size_t euroc_fields = 0;  // the first EuRoC row's column count, which every row must have
  int euroc_first_line = 0;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<std::string> fields;
  std::vector<double> v;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!is_data_line(line)) continue;
    if (std::string bad = split_fields(line, &fields); !bad.empty())
      return error_at(path, line_no, bad + " (" + to_string(format) + " format)");
    if (euroc) {
      if (euroc_fields == 0) {
        if (fields.size() < kEurocMinFields)
          return error_at(path, line_no,
                          "expected at least 8 comma-separated values (timestamp [ns], p_x, p_y, p_z, q_w, "
                          "q_x, q_y, q_z; euroc format), got " + std::to_string(fields.size()));
        euroc_fields = fields.size();
        euroc_first_line = line_no;
      } else if (fields.size() != euroc_fields) {
        return error_at(path, line_no,
                        "expected " + std::to_string(euroc_fields) + " values as on line " +
                            std::to_string(euroc_first_line) + " (euroc format), got " +
                            std::to_string(fields.size()));
      }
      int64_t ns = 0;
      SE3d pose;
      if (std::string bad = parse_euroc_row(fields, &ns, &pose); !bad.empty())
        return error_at(path, line_no, bad + " (euroc format)");
      traj.push_back(ns_to_seconds(ns), pose);
      traj.timestamps_ns.push_back(ns);
      continue;
    }
    std::string bad;
    if (!parse_numbers(fields, &v, &bad))
      return error_at(path, line_no, "expected a number, got '" + bad + "' (" + to_string(format) + " format)");
    if (v.size() != expected)
      return error_at(path, line_no,
                      "expected " + std::to_string(expected) + " numbers per line (" + to_string(format) +
                          " format), got " + std::to_string(v.size()));
    if (format == TrajectoryFormat::kTum) {
      if (!std::isfinite(v[0])) return error_at(path, line_no, "timestamp is not finite");
      const bool finite = std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]) &&
                          std::isfinite(v[4]) && std::isfinite(v[5]) && std::isfinite(v[6]) && std::isfinite(v[7]);
      const double qn = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
      if (finite && !(qn > 1e-9))
        return error_at(path, line_no, "quaternion has zero norm");
      SE3d pose = SE3d::Identity();
      if (finite) {
        pose = se3_from_tum(v[1], v[2], v[3], v[4], v[5], v[6], v[7]);
      } else {
        pose.matrix().setConstant(std::numeric_limits<double>::quiet_NaN());
      }
      traj.push_back(v[0], pose);
    } else {
      Mat4d m = Mat4d::Identity();
      const bool full = format == TrajectoryFormat::kReplica;
      for (int r = 0; r < (full ? 4 : 3); ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = v[r * 4 + c];
      if (is_finite(m)) {
        const std::string problem = check_pose_matrix(m, full);
        if (!problem.empty()) return error_at(path, line_no, problem + " (" + to_string(format) + " format)");
      }
      traj.push_back(static_cast<double>(traj.size()), se3_from_matrix(m));
    }
  }
  return traj;
}

Result<TrajectoryFormat> detect_trajectory_format_text(const std::string& text, const std::string& path,
                                                       const std::string& override_hint) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool euroc_header = false;  // a '#' line naming a nanosecond column, as EuRoC's first line does
  std::vector<std::string> fields;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!is_data_line(line)) {
      if (line.find("[ns]") != std::string::npos) euroc_header = true;
      continue;
    }
    if (std::string bad = split_fields(line, &fields); !bad.empty()) return error_at(path, line_no, bad);
    const size_t n = fields.size();
    const bool commas = line.find(',') != std::string::npos;
    if ((euroc_header && n >= kEurocMinFields) || (commas && n == 17)) return TrajectoryFormat::kEuroc;
    if (n == 8) return TrajectoryFormat::kTum;
    if (n == 12) return TrajectoryFormat::kKitti;
    if (n == 16) return TrajectoryFormat::kReplica;
    return error_at(path, line_no,
                    "cannot tell the trajectory format from " + std::to_string(n) +
                        " values (tum has 8, kitti 12, replica 16, euroc 17 comma-separated or a '#timestamp "
                        "[ns]' header line)" +
                        (override_hint.empty() ? std::string() : "; " + override_hint));
  }
  return error_at(path, "trajectory file has no poses");
}

Result<TrajectoryFormat> detect_trajectory_format(const std::string& path, const std::string& override_hint) {
  auto text = read_file(path);
  if (!text) return text.status();
  return detect_trajectory_format_text(*text, path, override_hint);
}

Result<Trajectory> read_trajectory(const std::string& path, TrajectoryFormat format) {
  auto text = read_file(path);
  if (!text) return text.status();
  return parse_trajectory(*text, format, path);
}

namespace {
// Shortest text that reads back to the same double (std::to_chars round-trip guarantee), so a
// write -> read cycle is exact; non-finite values are written as inf / -inf / nan.
void append_number(std::string* out, double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, res.ptr);
}
}  // namespace

std::string format_trajectory(const Trajectory& traj, TrajectoryFormat format) {
  std::string out;
  if (format == TrajectoryFormat::kTum) out += "# timestamp tx ty tz qx qy qz qw\n";
  // EuRoC's own header; evo and the EuRoC tools skip '#' lines.
  if (format == TrajectoryFormat::kEuroc)
    out += "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  const bool exact_ns = traj.timestamps_ns.size() == traj.size();
  for (size_t i = 0; i < traj.size(); ++i) {
    const SE3d& p = traj.world_from_cam[i];
    if (format == TrajectoryFormat::kTum || format == TrajectoryFormat::kEuroc) {
      const Quatd q = quat_of(p);
      const Vec3d t = p.translation();
      const bool tum = format == TrajectoryFormat::kTum;
      // The stamp: exact seconds from nanoseconds when the source had them (the text reads back
      // to the same double), else the shortest text of the double.
      if (!tum) {
        out += std::to_string(traj.stamp_ns(i));
      } else if (exact_ns) {
        out += ns_to_decimal_seconds(traj.timestamps_ns[i]);
      } else {
        append_number(&out, i < traj.timestamps.size() ? traj.timestamps[i] : static_cast<double>(i));
      }
      const double tum_vals[7] = {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
      const double euroc_vals[7] = {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()};
      for (double x : tum ? tum_vals : euroc_vals) {
        out += tum ? ' ' : ',';
        append_number(&out, x);
      }
      out += '\n';
    } else {
      const Mat4d m = p.matrix();
      const int rows = format == TrajectoryFormat::kReplica ? 4 : 3;
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < 4; ++c) {
          append_number(&out, m(r, c));
          out += (r == rows - 1 && c == 3) ? '\n' : ' ';
        }
    }
  }
  return out;
}

Status write_trajectory(const std::string& path, const Trajectory& traj, TrajectoryFormat format) {
  return write_file_atomic(path, format_trajectory(traj, format));
}

}  // namespace unislam
