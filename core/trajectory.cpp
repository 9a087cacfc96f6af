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
  else return false;
  return true;
}

std::string to_string(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::kTum: return "tum";
    case TrajectoryFormat::kReplica: return "replica";
    case TrajectoryFormat::kKitti: return "kitti";
  }
  return "?";
}

size_t Trajectory::count_non_finite() const {
  size_t n = 0;
  for (const auto& p : world_from_cam) n += is_finite(p) ? 0 : 1;
  return n;
}

namespace {
// Splits on whitespace (and commas, which some tools emit) and parses doubles, accepting
// inf/-inf/nan as data. Returns false on a token that is not a number.
bool parse_numbers(const std::string& line, std::vector<double>* out, std::string* bad) {
  out->clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (std::isspace(static_cast<unsigned char>(line[i])) || line[i] == ',')) ++i;
    if (i >= line.size()) break;
    size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j])) && line[j] != ',') ++j;
    const std::string tok = line.substr(i, j - i);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') {
      *bad = tok;
      return false;
    }
    out->push_back(v);
    i = j;
  }
  return true;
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

Result<Trajectory> parse_trajectory(const std::string& text, TrajectoryFormat format,
                                    const std::string& path) {
  Trajectory traj;
  traj.has_timestamps = format == TrajectoryFormat::kTum;
  const size_t expected = format == TrajectoryFormat::kTum ? 8 : format == TrajectoryFormat::kReplica ? 16 : 12;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<double> v;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::string bad;
    if (!parse_numbers(line, &v, &bad))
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
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    std::string tok;
    int n = 0;
    while (ss >> tok) ++n;
    if (n == 8) return TrajectoryFormat::kTum;
    if (n == 12) return TrajectoryFormat::kKitti;
    if (n == 16) return TrajectoryFormat::kReplica;
    return error_at(path, line_no,
                    "cannot tell the trajectory format from " + std::to_string(n) +
                        " values (tum has 8, kitti 12, replica 16)" +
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
  for (size_t i = 0; i < traj.size(); ++i) {
    const SE3d& p = traj.world_from_cam[i];
    if (format == TrajectoryFormat::kTum) {
      const Quatd q = quat_of(p);
      const Vec3d t = p.translation();
      const double stamp = i < traj.timestamps.size() ? traj.timestamps[i] : static_cast<double>(i);
      const double vals[8] = {stamp, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
      for (int k = 0; k < 8; ++k) {
        append_number(&out, vals[k]);
        out += k == 7 ? '\n' : ' ';
      }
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
