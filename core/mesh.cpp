// Triangle mesh utilities and the PLY reader/writer.
#include "core/mesh.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "core/fileutil.h"

namespace unislam {

Status TriangleMesh::Check() const {
  for (size_t i = 0; i < vertices.size(); ++i)
    if (!vertices[i].allFinite()) return Status::Error("vertex " + std::to_string(i) + " is not finite");
  const int64_t n = static_cast<int64_t>(vertices.size());
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (faces[f][k] < 0 || faces[f][k] >= n)
        return Status::Error("face " + std::to_string(f) + " references vertex " + std::to_string(faces[f][k]) +
               " but the mesh has " + std::to_string(n) + " vertices");
  if (!colors.empty() && colors.size() != vertices.size())
    return Status::Error("colour count " + std::to_string(colors.size()) + " differs from vertex count " +
           std::to_string(vertices.size()));
  return Status::Ok();
}

double TriangleMesh::area() const {
  double a = 0;
  for (const auto& f : faces) {
    const Vec3d v0 = vertices[f[0]].cast<double>(), v1 = vertices[f[1]].cast<double>(),
                v2 = vertices[f[2]].cast<double>();
    a += 0.5 * (v1 - v0).cross(v2 - v0).norm();
  }
  return a;
}

void TriangleMesh::bounds(Vec3f* lo, Vec3f* hi) const {
  lo->setConstant(std::numeric_limits<float>::infinity());
  hi->setConstant(-std::numeric_limits<float>::infinity());
  for (const auto& v : vertices) {
    *lo = lo->cwiseMin(v);
    *hi = hi->cwiseMax(v);
  }
}

void TriangleMesh::append(const TriangleMesh& other) {
  const int32_t off = static_cast<int32_t>(vertices.size());
  const bool colored = (has_colors() || vertices.empty()) && other.has_colors();
  if (!colored) colors.clear();
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  if (colored) colors.insert(colors.end(), other.colors.begin(), other.colors.end());
  for (const auto& f : other.faces) faces.push_back({f[0] + off, f[1] + off, f[2] + off});
}

void TriangleMesh::remove_unreferenced_vertices() {
  std::vector<int32_t> remap(vertices.size(), -1);
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) remap[f[k]] = 0;
  int32_t next = 0;
  std::vector<Vec3f> nv;
  std::vector<std::array<uint8_t, 3>> nc;
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (remap[i] < 0) continue;
    remap[i] = next++;
    nv.push_back(vertices[i]);
    if (has_colors()) nc.push_back(colors[i]);
  }
  for (auto& f : faces)
    for (int k = 0; k < 3; ++k) f[k] = remap[f[k]];
  vertices = std::move(nv);
  colors = std::move(nc);
}

TriangleMesh TriangleMesh::filter_faces(const std::vector<bool>& keep) const {
  UNISLAM_CHECK(keep.size() == faces.size(), "filter_faces needs one flag per face");
  TriangleMesh out;
  out.vertices = vertices;
  out.colors = colors;
  for (size_t f = 0; f < faces.size(); ++f)
    if (keep[f]) out.faces.push_back(faces[f]);
  out.remove_unreferenced_vertices();
  return out;
}

void TriangleMesh::transform(const SE3d& t) {
  const Eigen::Matrix3f r = t.linear().cast<float>();
  const Vec3f tr = t.translation().cast<float>();
  for (auto& v : vertices) v = r * v + tr;
}

// ---------------------------------------------------------------------------------------------
// PLY reader

namespace {

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64, kInvalid };

PlyType parse_ply_type(const std::string& s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUInt8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUInt16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUInt32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return PlyType::kInvalid;
}

int ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUInt8: return 1;
    case PlyType::kInt16: case PlyType::kUInt16: return 2;
    case PlyType::kInt32: case PlyType::kUInt32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
    default: return 0;
  }
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kInvalid;
  bool is_list = false;
  PlyType count_type = PlyType::kInvalid;
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> props;
};

enum class PlyFormat { kAscii, kBinaryLE, kBinaryBE };

// Decodes one value of type t stored at p (the caller checked the bounds).
inline double decode_value(PlyType t, const char* p, bool big_endian) {
  const int sz = ply_type_size(t);
  char b[8];
  std::memcpy(b, p, sz);
  if (big_endian) std::reverse(b, b + sz);
  switch (t) {
    case PlyType::kInt8: { int8_t v; std::memcpy(&v, b, 1); return v; }
    case PlyType::kUInt8: { uint8_t v; std::memcpy(&v, b, 1); return v; }
    case PlyType::kInt16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case PlyType::kUInt16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case PlyType::kInt32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case PlyType::kUInt32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case PlyType::kFloat32: { float v; std::memcpy(&v, b, 4); return v; }
    case PlyType::kFloat64: { double v; std::memcpy(&v, b, 8); return v; }
    default: return 0;
  }
}

// A cursor over the body that reports truncation instead of reading past the end.
class BinaryCursor {
 public:
  BinaryCursor(const char* p, size_t n, bool big_endian) : p_(p), end_(p + n), big_(big_endian) {}
  bool read(PlyType t, double* out) {
    const int sz = ply_type_size(t);
    if (sz == 0 || end_ - p_ < sz) return false;
    *out = decode_value(t, p_, big_);
    p_ += sz;
    return true;
  }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  // Direct access for the fixed-layout fast paths, which check remaining() themselves.
  const char* data() const { return p_; }
  void skip(size_t n) { p_ += n; }
  bool big_endian() const { return big_; }

 private:
  const char* p_;
  const char* end_;
  bool big_;
};

// Whitespace tokens of the ASCII body, tracking the line for messages.
class AsciiCursor {
 public:
  AsciiCursor(const std::string& s, size_t pos, int line) : s_(s), pos_(pos), line_(line) {}
  // Moves to the next token, so that line() is the line it starts on.
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  bool read(double* out) {
    skip_space();
    if (pos_ >= s_.size()) return false;
    const char* start = s_.c_str() + pos_;
    char* end = nullptr;
    *out = std::strtod(start, &end);
    if (end == start) return false;
    pos_ += static_cast<size_t>(end - start);
    return true;
  }
  int line() const { return line_; }
  size_t remaining() const { return pos_ < s_.size() ? s_.size() - pos_ : 0; }

 private:
  const std::string& s_;
  size_t pos_;
  int line_;
};

}  // namespace

Result<TriangleMesh> read_ply(const std::string& path) {
  auto file = read_file(path);
  if (!file) return file.status();
  const std::string& data = *file;
  if (data.compare(0, 3, "ply") != 0) return error_at(path, 1, "not a PLY file (expected 'ply' magic)");

  // Header.
  size_t pos = 0;
  int line_no = 0;
  PlyFormat fmt = PlyFormat::kAscii;
  bool have_format = false;
  std::vector<PlyElement> elements;
  bool header_done = false;
  while (pos < data.size()) {
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) break;
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "ply" || kw == "comment" || kw == "obj_info" || kw.empty()) continue;
    if (kw == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii") fmt = PlyFormat::kAscii;
      else if (f == "binary_little_endian") fmt = PlyFormat::kBinaryLE;
      else if (f == "binary_big_endian") fmt = PlyFormat::kBinaryBE;
      else return error_at(path, line_no, "unknown PLY format '" + f + "'");
      have_format = true;
    } else if (kw == "element") {
      PlyElement e;
      long long count = -1;
      ls >> e.name >> count;
      if (!ls || count < 0) return error_at(path, line_no, "malformed element line (expected 'element NAME COUNT')");
      e.count = static_cast<size_t>(count);
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) return error_at(path, line_no, "property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = parse_ply_type(ct);
        p.type = parse_ply_type(it);
        if (p.count_type == PlyType::kInvalid || p.type == PlyType::kInvalid || p.name.empty())
          return error_at(path, line_no, "malformed list property (expected 'property list COUNT_TYPE INDEX_TYPE NAME')");
      } else {
        p.type = parse_ply_type(t);
        ls >> p.name;
        if (p.type == PlyType::kInvalid || p.name.empty())
          return error_at(path, line_no, "unknown property type '" + t + "'");
      }
      elements.back().props.push_back(p);
    } else if (kw == "end_header") {
      header_done = true;
      break;
    } else {
      return error_at(path, line_no, "unexpected header keyword '" + kw + "'");
    }
  }
  if (!header_done) return error_at(path, line_no, "PLY header has no end_header");
  if (!have_format) return error_at(path, line_no, "PLY header has no format line");

  TriangleMesh mesh;
  const int body_line = line_no + 1;
  const bool ascii = fmt == PlyFormat::kAscii;
  BinaryCursor bin(data.data() + pos, data.size() - pos, fmt == PlyFormat::kBinaryBE);
  AsciiCursor asc(data, pos, body_line);
  auto read_value = [&](PlyType t, double* v) { return ascii ? asc.read(v) : bin.read(t, v); };
  auto where = [&]() { return ascii ? asc.line() : 0; };
  auto truncated = [&](const PlyElement& e, size_t i) {
    return error_at(path, where(),
                    "file ends inside element '" + e.name + "' " + std::to_string(i) + " of " +
                        std::to_string(e.count) + " the header declares (truncated, or the header lies about its size)");
  };
  // A header may declare any count; before allocating or looping, check that the body can hold
  // that many records at their smallest (1 byte a count or value in binary, 1 char a token in
  // ASCII), so a lying header is an error instead of a huge allocation.
  auto check_fits = [&](const PlyElement& e) {
    size_t min_record = 0;
    for (const auto& p : e.props) min_record += ascii ? 1 : ply_type_size(p.is_list ? p.count_type : p.type);
    if (min_record == 0) return Status::Ok();
    if (ascii) asc.skip_space();  // messages name the line the element starts on
    const size_t remaining = ascii ? asc.remaining() : bin.remaining();
    if (e.count > remaining / min_record) return truncated(e, 0);
    return Status::Ok();
  };
  // A list count must be a non-negative integer that the rest of the file can hold.
  auto read_count = [&](const PlyElement& e, size_t i, const PlyProperty& p, size_t* count) {
    double cnt;
    if (!read_value(p.count_type, &cnt)) return truncated(e, i);
    const size_t remaining = ascii ? asc.remaining() : bin.remaining() / ply_type_size(p.type);
    if (!(cnt >= 0) || cnt != std::floor(cnt) || cnt > static_cast<double>(remaining))
      return error_at(path, where(),
                      "element '" + e.name + "' " + std::to_string(i) + ": list '" + p.name +
                          "' has an invalid count (expected a non-negative integer the file can hold)");
    *count = static_cast<size_t>(cnt);
    return Status::Ok();
  };
  // Reads (and discards) one element record, or the named properties into vals / poly.
  auto read_record = [&](const PlyElement& e, size_t i, std::vector<double>* vals, int list_index,
                         std::vector<double>* list) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& p = e.props[k];
      double v;
      if (p.is_list) {
        size_t cnt = 0;
        Status s = read_count(e, i, p, &cnt);
        if (!s) return s;
        const bool keep = static_cast<int>(k) == list_index;
        if (keep) list->clear();
        for (size_t c = 0; c < cnt; ++c) {
          if (!read_value(p.type, &v)) return truncated(e, i);
          if (keep) list->push_back(v);
        }
      } else {
        if (!read_value(p.type, &v)) return truncated(e, i);
        if (vals) (*vals)[k] = v;
      }
    }
    return Status::Ok();
  };

  for (const auto& e : elements) {
    Status fits = check_fits(e);
    if (!fits) return fits;
    if (e.props.empty()) continue;  // nothing stored, whatever the count
    if (e.name == "vertex") {
      int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
      for (size_t k = 0; k < e.props.size(); ++k) {
        const auto& n = e.props[k].name;
        if (e.props[k].is_list) continue;
        if (n == "x") ix = k; else if (n == "y") iy = k; else if (n == "z") iz = k;
        else if (n == "red" || n == "r") ir = k; else if (n == "green" || n == "g") ig = k;
        else if (n == "blue" || n == "b") ib = k;
      }
      if (ix < 0 || iy < 0 || iz < 0) return error_at(path, "vertex element lacks x, y or z");
      const bool colored = ir >= 0 && ig >= 0 && ib >= 0;
      mesh.vertices.resize(e.count);
      if (colored) mesh.colors.resize(e.count);
      std::vector<double> vals(e.props.size()), unused;
      auto to_u8 = [&](int k) {
        const bool is_float = e.props[k].type == PlyType::kFloat32 || e.props[k].type == PlyType::kFloat64;
        const double v = is_float ? vals[k] * 255.0 : vals[k];
        if (!(v > 0)) return uint8_t{0};  // also NaN
        if (v >= 255) return uint8_t{255};
        return static_cast<uint8_t>(std::lround(v));
      };
      const bool fixed_size = !ascii && std::none_of(e.props.begin(), e.props.end(),
                                                     [](const PlyProperty& p) { return p.is_list; });
      if (fixed_size) {
        // Binary without lists: every record has the same layout, so read the wanted properties
        // at their offsets (check_fits has verified that count records fit).
        std::vector<size_t> offset(e.props.size());
        size_t record = 0;
        for (size_t k = 0; k < e.props.size(); ++k) {
          offset[k] = record;
          record += ply_type_size(e.props[k].type);
        }
        const char* base = bin.data();
        const bool big = bin.big_endian();
        const int wanted[6] = {ix, iy, iz, ir, ig, ib};
        const int n_wanted = colored ? 6 : 3;
        for (size_t i = 0; i < e.count; ++i) {
          const char* r = base + i * record;
          for (int w = 0; w < n_wanted; ++w) vals[wanted[w]] = decode_value(e.props[wanted[w]].type, r + offset[wanted[w]], big);
          mesh.vertices[i] = Vec3f(static_cast<float>(vals[ix]), static_cast<float>(vals[iy]), static_cast<float>(vals[iz]));
          if (colored) mesh.colors[i] = {to_u8(ir), to_u8(ig), to_u8(ib)};
        }
        bin.skip(e.count * record);
      } else {
        for (size_t i = 0; i < e.count; ++i) {
          Status s = read_record(e, i, &vals, -1, &unused);
          if (!s) return s;
          mesh.vertices[i] = Vec3f(static_cast<float>(vals[ix]), static_cast<float>(vals[iy]), static_cast<float>(vals[iz]));
          if (colored) mesh.colors[i] = {to_u8(ir), to_u8(ig), to_u8(ib)};
        }
      }
    } else if (e.name == "face") {
      int iv = -1;
      for (size_t k = 0; k < e.props.size(); ++k)
        if (e.props[k].is_list && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index")) iv = k;
      if (iv < 0) return error_at(path, "face element lacks a vertex_indices list");
      mesh.faces.reserve(e.count);
      std::vector<double> poly;
      std::vector<int32_t> idx;
      auto add_polygon = [&](size_t i) {
        if (idx.size() < 3) return error_at(path, where(), "face " + std::to_string(i) + " has fewer than 3 vertices");
        // Polygons are fan-triangulated around their first vertex.
        for (size_t c = 1; c + 1 < idx.size(); ++c) mesh.faces.push_back({idx[0], idx[c], idx[c + 1]});
        return Status::Ok();
      };
      const PlyProperty& list = e.props[iv];
      const bool common_layout = !ascii && !bin.big_endian() && e.props.size() == 1 &&
                                 list.count_type == PlyType::kUInt8 &&
                                 (list.type == PlyType::kInt32 || list.type == PlyType::kUInt32);
      if (common_layout) {
        // What nearly every writer emits (and ours does): a uchar count then 32-bit indices.
        const bool is_unsigned = list.type == PlyType::kUInt32;
        for (size_t i = 0; i < e.count; ++i) {
          if (bin.remaining() < 1) return truncated(e, i);
          const size_t cnt = static_cast<uint8_t>(*bin.data());
          if (bin.remaining() < 1 + 4 * cnt) return truncated(e, i);
          idx.resize(cnt);
          // An empty idx has no buffer, and memcpy to null is undefined even for 0 bytes (fuzz_ply).
          if (cnt > 0) std::memcpy(idx.data(), bin.data() + 1, 4 * cnt);
          bin.skip(1 + 4 * cnt);
          if (is_unsigned)
            for (int32_t v : idx)
              if (v < 0)  // a uint32 above INT32_MAX
                return error_at(path, "face " + std::to_string(i) + " has a vertex index that is not a 32-bit integer");
          Status s = add_polygon(i);
          if (!s) return s;
        }
      } else {
        for (size_t i = 0; i < e.count; ++i) {
          Status s = read_record(e, i, nullptr, iv, &poly);
          if (!s) return s;
          idx.clear();
          for (double v : poly) {
            if (v != std::floor(v) || v < std::numeric_limits<int32_t>::min() || v > std::numeric_limits<int32_t>::max())
              return error_at(path, where(), "face " + std::to_string(i) + " has a vertex index that is not a 32-bit integer");
            idx.push_back(static_cast<int32_t>(v));
          }
          s = add_polygon(i);
          if (!s) return s;
        }
      }
    } else {
      // Unknown element: skip its data.
      std::vector<double> unused;
      for (size_t i = 0; i < e.count; ++i) {
        Status s = read_record(e, i, nullptr, -1, &unused);
        if (!s) return s;
      }
    }
  }
  const std::string problem = mesh.Check().message();
  if (!problem.empty()) return error_at(path, problem);
  return mesh;
}

Status write_ply(const std::string& path, const TriangleMesh& mesh, PlyEncoding encoding) {
  const std::string problem = mesh.Check().message();
  UNISLAM_CHECK(problem.empty(), "write_ply of an invalid mesh: " + problem);
  const bool colored = mesh.has_colors();
  std::string out;
  out += "ply\nformat ";
  out += encoding == PlyEncoding::kAscii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
  out += "comment written by unislam\n";
  out += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (colored) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "element face " + std::to_string(mesh.faces.size()) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";
  static_assert(std::endian::native == std::endian::little, "binary PLY writer assumes little endian");
  if (encoding == PlyEncoding::kAscii) {
    char buf[256];
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      const auto& v = mesh.vertices[i];
      int n = std::snprintf(buf, sizeof(buf), "%.9g %.9g %.9g", v.x(), v.y(), v.z());
      out.append(buf, n);
      if (colored) {
        n = std::snprintf(buf, sizeof(buf), " %d %d %d", mesh.colors[i][0], mesh.colors[i][1], mesh.colors[i][2]);
        out.append(buf, n);
      }
      out += '\n';
    }
    for (const auto& f : mesh.faces) {
      const int n = std::snprintf(buf, sizeof(buf), "3 %d %d %d\n", f[0], f[1], f[2]);
      out.append(buf, n);
    }
  } else {
    const size_t vsize = 12 + (colored ? 3 : 0);
    size_t off = out.size();
    out.resize(off + vsize * mesh.vertices.size() + 13 * mesh.faces.size());
    char* p = out.data() + off;
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      std::memcpy(p, mesh.vertices[i].data(), 12);
      p += 12;
      if (colored) {
        std::memcpy(p, mesh.colors[i].data(), 3);
        p += 3;
      }
    }
    for (const auto& f : mesh.faces) {
      *p++ = 3;
      std::memcpy(p, f.data(), 12);
      p += 12;
    }
  }
  return write_file_atomic(path, out);
}

}  // namespace unislam
