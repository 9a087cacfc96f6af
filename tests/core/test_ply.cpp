// PLY I/O: round trips (ASCII and binary, with and without colours), hand-written binary files
// with extra vertex/face properties and extra elements, double vertices, list count types,
// polygon triangulation, big endian, and bad input (lying headers, bad indices, missing files).
#include <gtest/gtest.h>

#include <bit>
#include <cstring>

#include "core/fileutil.h"
#include "core/mesh.h"
#include "core/rng.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {

using test::Contains;
using test::TempDir;

TriangleMesh random_mesh(uint64_t seed, int nv, int nf, bool colored) {
  Rng rng(seed);
  TriangleMesh m;
  for (int i = 0; i < nv; ++i)
    m.vertices.emplace_back(static_cast<float>(rng.uniform(-3, 3)), static_cast<float>(rng.uniform(-3, 3)),
                            static_cast<float>(rng.normal() * 1e-3));
  for (int f = 0; f < nf; ++f)
    m.faces.push_back({static_cast<int32_t>(rng.uniform_int(nv)), static_cast<int32_t>(rng.uniform_int(nv)),
                       static_cast<int32_t>(rng.uniform_int(nv))});
  if (colored)
    for (int i = 0; i < nv; ++i)
      m.colors.push_back({static_cast<uint8_t>(rng.uniform_int(256)), static_cast<uint8_t>(rng.uniform_int(256)),
                          static_cast<uint8_t>(rng.uniform_int(256))});
  return m;
}

void expect_same_mesh(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]) << "vertex " << i;
  for (size_t i = 0; i < a.faces.size(); ++i) EXPECT_EQ(a.faces[i], b.faces[i]) << "face " << i;
  for (size_t i = 0; i < a.colors.size(); ++i) EXPECT_EQ(a.colors[i], b.colors[i]) << "colour " << i;
}

// Little-endian byte builder for hand-written binary PLY bodies.
struct Bytes {
  std::string s;
  bool big_endian = false;
  template <class T>
  Bytes& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian) std::reverse(b, b + sizeof(T));
    s.append(b, sizeof(T));
    return *this;
  }
};

TEST(Ply, RoundTripAllEncodingsWithAndWithoutColours) {
  TempDir dir;
  for (bool colored : {false, true})
    for (auto enc : {PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian}) {
      const TriangleMesh m = random_mesh(31 + colored, 60, 100, colored);
      const std::string path = dir.file(std::string("m_") + (colored ? "c" : "n") +
                                        (enc == PlyEncoding::kAscii ? "_ascii.ply" : "_bin.ply"));
      ASSERT_TRUE(write_ply(path, m, enc).ok());
      auto r = read_ply(path);
      ASSERT_TRUE(r.ok()) << r.status().message();
      EXPECT_EQ(r->has_colors(), colored);
      expect_same_mesh(m, *r);
    }
}

TEST(Ply, EmptyMeshRoundTrips) {
  TempDir dir;
  TriangleMesh m;
  ASSERT_TRUE(write_ply(dir.file("e.ply"), m).ok());
  auto r = read_ply(dir.file("e.ply"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->vertices.empty());
  EXPECT_TRUE(r->faces.empty());
}

// A binary file as MeshLab/Open3D write them, with properties and elements the reader must skip.
std::string binary_with_extras(bool big_endian) {
  std::string h =
      std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
      " 1.0\n"
      "comment hand-written test file\n"
      "obj_info extra elements and properties everywhere\n"
      "element camera 1\n"
      "property float view_px\n"
      "property list uchar int stuff\n"
      "element vertex 4\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property float nx\n"
      "property float ny\n"
      "property float nz\n"
      "property double quality\n"
      "property uchar red\n"
      "property uchar green\n"
      "property uchar blue\n"
      "property uchar alpha\n"
      "property list uchar float texcoord\n"
      "element material 2\n"
      "property short id\n"
      "element face 2\n"
      "property uchar flags\n"
      "property list uchar int vertex_indices\n"
      "property float face_quality\n"
      "property list uchar float texcoord\n"
      "element edge 1\n"
      "property int vertex1\n"
      "property int vertex2\n"
      "end_header\n";
  Bytes b;
  b.big_endian = big_endian;
  // camera
  b.put<float>(1.5f).put<uint8_t>(2).put<int32_t>(7).put<int32_t>(8);
  // vertices
  const float xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.25f}};
  for (int i = 0; i < 4; ++i) {
    b.put<float>(xyz[i][0]).put<float>(xyz[i][1]).put<float>(xyz[i][2]);
    b.put<float>(0).put<float>(0).put<float>(1);
    b.put<double>(0.5 * i);
    b.put<uint8_t>(static_cast<uint8_t>(10 * i)).put<uint8_t>(static_cast<uint8_t>(20 * i)).put<uint8_t>(255);
    b.put<uint8_t>(128);
    b.put<uint8_t>(static_cast<uint8_t>(i % 3));  // texcoord list of i % 3 floats
    for (int k = 0; k < i % 3; ++k) b.put<float>(0.1f * k);
  }
  // material
  b.put<int16_t>(3).put<int16_t>(4);
  // faces
  b.put<uint8_t>(9).put<uint8_t>(3).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2).put<float>(0.7f);
  b.put<uint8_t>(6).put<float>(0).put<float>(0).put<float>(1).put<float>(0).put<float>(1).put<float>(1);
  b.put<uint8_t>(9).put<uint8_t>(3).put<int32_t>(0).put<int32_t>(2).put<int32_t>(3).put<float>(0.8f);
  b.put<uint8_t>(0);
  // edge
  b.put<int32_t>(0).put<int32_t>(1);
  return h + b.s;
}

void expect_extras_mesh(const TriangleMesh& m) {
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(m.vertices[3], Vec3f(0, 1, 0.25f));
  EXPECT_EQ(m.vertices[2], Vec3f(1, 1, 0));
  EXPECT_EQ(m.faces[0], (std::array<int32_t, 3>{0, 1, 2}));
  EXPECT_EQ(m.faces[1], (std::array<int32_t, 3>{0, 2, 3}));
  ASSERT_TRUE(m.has_colors());
  EXPECT_EQ(m.colors[2], (std::array<uint8_t, 3>{20, 40, 255}));
}

TEST(Ply, BinaryWithExtraPropertiesAndElements) {
  TempDir dir;
  const std::string path = dir.file("extras.ply");
  ASSERT_TRUE(write_file_atomic(path, binary_with_extras(false)).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  expect_extras_mesh(*r);
}

TEST(Ply, BigEndianWithExtraPropertiesAndElements) {
  TempDir dir;
  const std::string path = dir.file("extras_be.ply");
  ASSERT_TRUE(write_file_atomic(path, binary_with_extras(true)).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  expect_extras_mesh(*r);
}

TEST(Ply, DoubleVerticesAndIntListCounts) {
  TempDir dir;
  for (bool big_endian : {false, true}) {
    const std::string path = dir.file(big_endian ? "double_be.ply" : "double.ply");
    std::string h = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                    "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty short extra\n"
                    "element face 1\nproperty list int uint vertex_index\nend_header\n";
    Bytes b;
    b.big_endian = big_endian;
    const double v[3][3] = {{0.1, 0.2, 0.3}, {1.0 / 3.0, 2e-8, -7.25}, {123.456789012345, 0, 1}};
    for (const auto& p : v) b.put(p[0]).put(p[1]).put(p[2]).put<uint8_t>(1).put<uint8_t>(2).put<uint8_t>(3).put<int16_t>(-9);
    b.put<int32_t>(3).put<uint32_t>(2).put<uint32_t>(1).put<uint32_t>(0);
    ASSERT_TRUE(write_file_atomic(path, h + b.s).ok());
    auto r = read_ply(path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->vertices.size(), 3u);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(r->vertices[i][k], static_cast<float>(v[i][k]));
    ASSERT_EQ(r->faces.size(), 1u);
    EXPECT_EQ(r->faces[0], (std::array<int32_t, 3>{2, 1, 0}));
    ASSERT_TRUE(r->has_colors());
    EXPECT_EQ(r->colors[2], (std::array<uint8_t, 3>{1, 2, 3}));
  }
}

TEST(Ply, UshortCountsAndFloatColours) {
  TempDir dir;
  const std::string path = dir.file("ushort.ply");
  std::string h =
      "ply\nformat binary_little_endian 1.0\n"
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float red\nproperty float green\nproperty float blue\n"
      "element face 1\nproperty list ushort int vertex_indices\nend_header\n";
  Bytes b;
  for (int i = 0; i < 3; ++i) b.put<float>(i).put<float>(0).put<float>(0).put<float>(1.0f).put<float>(0.5f).put<float>(0);
  b.put<uint16_t>(3).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2);
  ASSERT_TRUE(write_file_atomic(path, h + b.s).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->has_colors());
  EXPECT_EQ(r->colors[1], (std::array<uint8_t, 3>{255, 128, 0}));  // 0.5 * 255 = 127.5 rounds up
}

TEST(Ply, PolygonsAreFanTriangulated) {
  TempDir dir;
  const std::string path = dir.file("poly.ply");
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 3\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n2 1 0\n"
      "4 0 1 2 3\n"
      "3 1 4 5\n"
      "5 0 1 4 5 2\n";
  ASSERT_TRUE(write_file_atomic(path, text).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::vector<std::array<int32_t, 3>> want = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {0, 1, 4}, {0, 4, 5}, {0, 5, 2}};
  EXPECT_EQ(r->faces, want);
  // The quad's two triangles cover its full area (1 m^2); the triangle 0.5; the pentagon 1.5.
  TriangleMesh quad = *r;
  quad.faces.resize(2);
  EXPECT_NEAR(quad.area(), 1.0, 1e-12);
  EXPECT_NEAR(r->area(), 1.0 + 0.5 + 1.5, 1e-12);
}

TEST(Ply, BinaryPolygonsAndUnsignedIndices) {
  TempDir dir;
  const std::string path = dir.file("quads.ply");
  const std::string h =
      "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar uint vertex_indices\nend_header\n";
  auto body = [](uint32_t last_index) {
    Bytes b;
    const float v[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 0}};
    for (const auto& p : v) b.put<float>(p[0]).put<float>(p[1]).put<float>(0);
    b.put<uint8_t>(4).put<uint32_t>(0).put<uint32_t>(1).put<uint32_t>(2).put<uint32_t>(3);
    b.put<uint8_t>(3).put<uint32_t>(1).put<uint32_t>(4).put<uint32_t>(last_index);
    return b.s;
  };
  ASSERT_TRUE(write_file_atomic(path, h + body(2)).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::vector<std::array<int32_t, 3>> want = {{0, 1, 2}, {0, 2, 3}, {1, 4, 2}};
  EXPECT_EQ(r->faces, want);
  // An unsigned index beyond int32 is an error, not a negative index.
  ASSERT_TRUE(write_file_atomic(path, h + body(3000000000u)).ok());
  auto bad = read_ply(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(Contains(bad.status().message(), path));
  EXPECT_TRUE(Contains(bad.status().message(), "face 1"));
  // A face with fewer than three indices.
  std::string two = h + body(2);
  two[two.size() - 13] = 2;  // the second face's count byte
  ASSERT_TRUE(write_file_atomic(path, two.substr(0, two.size() - 4)).ok());
  auto short_face = read_ply(path);
  ASSERT_FALSE(short_face.ok());
  EXPECT_TRUE(Contains(short_face.status().message(), "fewer than 3"));
}

TEST(Ply, AsciiWithExtraPropertiesAndCrlf) {
  TempDir dir;
  const std::string path = dir.file("ascii.ply");
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment crlf\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\n"
      "property float z\r\nproperty float nx\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
      "element face 1\r\nproperty list uchar int vertex_indices\r\nproperty int flags\r\nend_header\r\n"
      "0 0 0 1 1 2 3\r\n1 0 0 1 4 5 6\r\n0 1 0 1 7 8 9\r\n3 0 1 2 42\r\n";
  ASSERT_TRUE(write_file_atomic(path, text).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->faces.size(), 1u);
  EXPECT_EQ(r->colors[2], (std::array<uint8_t, 3>{7, 8, 9}));
  EXPECT_EQ(r->vertices[1], Vec3f(1, 0, 0));
}

std::string small_binary(int declared_vertices, int declared_faces, int body_vertices, int body_faces) {
  std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(declared_vertices) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(declared_faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  Bytes b;
  for (int i = 0; i < body_vertices; ++i) b.put<float>(i).put<float>(i % 2).put<float>(0);
  for (int f = 0; f < body_faces; ++f) b.put<uint8_t>(3).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2);
  return h + b.s;
}

TEST(Ply, HeaderThatLiesAboutItsSizeIsAClearError) {
  TempDir dir;
  const std::string path = dir.file("liar.ply");
  struct Case {
    int dv, df, bv, bf;
  };
  for (const Case& c : {Case{10, 2, 4, 2}, Case{4, 5, 4, 2}, Case{4, 2, 4, 1}, Case{2000000000, 1, 4, 1},
                        Case{4, 2000000000, 4, 2}}) {
    ASSERT_TRUE(write_file_atomic(path, small_binary(c.dv, c.df, c.bv, c.bf)).ok());
    auto r = read_ply(path);
    ASSERT_FALSE(r.ok()) << c.dv << " " << c.df;
    EXPECT_TRUE(Contains(r.status().message(), path));
    EXPECT_TRUE(Contains(r.status().message(), "header"));
  }
  // The honest version of the same file reads.
  ASSERT_TRUE(write_file_atomic(path, small_binary(4, 2, 4, 2)).ok());
  EXPECT_TRUE(read_ply(path).ok());
}

// A header claiming 10^12 faces in a file of under 1 kB: refused before the face list is
// reserved (the reservation is bounded by what the rest of the file can hold), with the exact
// message, in binary and in ASCII.
TEST(Ply, TrillionFacesInAKilobyteAreAnErrorNotABadAlloc) {
  TempDir dir;
  const std::string bin = dir.file("trillion.ply"), asc = dir.file("trillion_ascii.ply");
  const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nelement face 1000000000000\nproperty list uchar int vertex_indices\n"
                           "end_header\n";
  Bytes b;
  for (int i = 0; i < 3; ++i) b.put<float>(i).put<float>(i % 2).put<float>(0);
  for (int f = 0; f < 40; ++f) b.put<uint8_t>(3).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2);
  ASSERT_LT(head.size() + b.s.size(), 1000u);
  ASSERT_TRUE(write_file_atomic(bin, head + b.s).ok());
  auto r = read_ply(bin);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), bin + ": file ends inside element 'face' 0 of 1000000000000 the header declares "
                                        "(truncated, or the header lies about its size)");
  std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                     "element face 1000000000000\nproperty list uchar int vertex_indices\nend_header\n"
                     "0 0 0\n1 0 0\n0 1 0\n";
  for (int f = 0; f < 40; ++f) text += "3 0 1 2\n";
  ASSERT_TRUE(write_file_atomic(asc, text).ok());
  auto a = read_ply(asc);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().message(), asc + ":13: file ends inside element 'face' 0 of 1000000000000 the header declares "
                                        "(truncated, or the header lies about its size)");
}

TEST(Ply, AsciiHeaderThatLiesAboutItsSizeIsAClearError) {
  TempDir dir;
  const std::string path = dir.file("liar_ascii.ply");
  for (const std::string count : {"5", "4000000000", "99999999999999"}) {
    const std::string text = "ply\nformat ascii 1.0\nelement vertex " + count +
                             "\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                             "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    ASSERT_TRUE(write_file_atomic(path, text).ok());
    auto r = read_ply(path);
    ASSERT_FALSE(r.ok()) << count;
    EXPECT_TRUE(Contains(r.status().message(), path));
  }
}

TEST(Ply, AbsurdListCountsAreErrorsNotCrashes) {
  TempDir dir;
  const std::string path = dir.file("lists.ply");
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property list uchar float extra\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (const std::string bad_vertex : {"0 0 0 1e30 1", "0 0 0 -5 1", "0 0 0 nan", "0 0 0 2.5 1 1"}) {
    ASSERT_TRUE(write_file_atomic(path, head + bad_vertex + "\n1 0 0 0\n0 1 0 0\n3 0 1 2\n").ok());
    auto r = read_ply(path);
    EXPECT_FALSE(r.ok()) << bad_vertex;
    if (!r.ok()) {
      EXPECT_TRUE(Contains(r.status().message(), path));
    }
  }
  for (const std::string bad_face : {"1e30 0 1 2", "-3 0 1 2", "3 0 1 1e20", "3 0 1 1.5"}) {
    ASSERT_TRUE(write_file_atomic(path, head + "0 0 0 0\n1 0 0 0\n0 1 0 0\n" + bad_face + "\n").ok());
    auto r = read_ply(path);
    EXPECT_FALSE(r.ok()) << bad_face;
    if (!r.ok()) {
      EXPECT_TRUE(Contains(r.status().message(), path));
    }
  }
}

TEST(Ply, OutOfRangeFaceIndexIsAnError) {
  TempDir dir;
  const std::string path = dir.file("range.ply");
  std::string h =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int bad : {3, -1, 1000000}) {
    Bytes b;
    for (int i = 0; i < 3; ++i) b.put<float>(i).put<float>(0).put<float>(0);
    b.put<uint8_t>(3).put<int32_t>(0).put<int32_t>(bad).put<int32_t>(1);
    ASSERT_TRUE(write_file_atomic(path, h + b.s).ok());
    auto r = read_ply(path);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_TRUE(Contains(r.status().message(), path));
    EXPECT_TRUE(Contains(r.status().message(), "references vertex " + std::to_string(bad)));
  }
}

// Found by fuzz_ply: a face with count 0 in the common binary layout copied 0 bytes to a null
// buffer (undefined behaviour) before the face was refused.
TEST(Ply, BinaryFaceWithNoIndicesIsAnError) {
  TempDir dir;
  const std::string path = dir.file("empty_face.ply");
  const std::string h =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  Bytes b;
  for (int i = 0; i < 3; ++i) b.put<float>(i).put<float>(0).put<float>(0);
  b.put<uint8_t>(0);
  ASSERT_TRUE(write_file_atomic(path, h + b.s).ok());
  auto r = read_ply(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), path + ": face 0 has fewer than 3 vertices");
}

TEST(Ply, MalformedHeadersAreNamed) {
  TempDir dir;
  const std::string path = dir.file("bad.ply");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"OFF\n3 1 0\n", "not a PLY"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "end_header"},
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "format"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "quad"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element"},
      {"ply\nformat ascii 1.0\nelement vertex -2\nend_header\n", "element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n", "x, y or z"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty int v\nend_header\n0 0 0\n1\n",
       "vertex_indices"},
      {"ply\nelement vertex 0\nend_header\n", "format"},
      {"", "not a PLY"},
  };
  for (const auto& [text, what] : cases) {
    ASSERT_TRUE(write_file_atomic(path, text).ok());
    auto r = read_ply(path);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_TRUE(Contains(r.status().message(), path)) << text;
    EXPECT_TRUE(Contains(r.status().message(), what)) << text;
  }
}

TEST(Ply, NonFiniteVertexIsAnError) {
  TempDir dir;
  const std::string path = dir.file("nan.ply");
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n";
  ASSERT_TRUE(write_file_atomic(path, text).ok());
  auto r = read_ply(path);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "vertex 1 is not finite"));
}

TEST(Ply, MissingFileIsNamed) {
  auto r = read_ply("/nonexistent/folder/mesh.ply");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "/nonexistent/folder/mesh.ply"));
}

TEST(Ply, MeshUtilities) {
  TriangleMesh a;
  a.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  a.faces = {{0, 1, 2}};
  a.colors = {{1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}};
  EXPECT_NEAR(a.area(), 0.5, 1e-12);
  Vec3f lo, hi;
  a.bounds(&lo, &hi);
  EXPECT_EQ(lo, Vec3f(0, 0, 0));
  EXPECT_EQ(hi, Vec3f(5, 5, 5));
  TriangleMesh b = a;
  b.remove_unreferenced_vertices();
  EXPECT_EQ(b.vertices.size(), 3u);
  EXPECT_EQ(b.colors.size(), 3u);
  TriangleMesh c = a;
  c.append(b);
  EXPECT_EQ(c.vertices.size(), 7u);
  EXPECT_EQ(c.faces[1], (std::array<int32_t, 3>{4, 5, 6}));
  EXPECT_TRUE(c.has_colors());
  EXPECT_EQ(c.Check().message(), "");
  const TriangleMesh d = c.filter_faces({false, true});
  EXPECT_EQ(d.faces.size(), 1u);
  EXPECT_EQ(d.vertices.size(), 3u);
  EXPECT_EQ(d.faces[0], (std::array<int32_t, 3>{0, 1, 2}));
  TriangleMesh e = b;
  e.transform(se3_from_quat_trans(Quatd::Identity(), Vec3d(1, 2, 3)));
  EXPECT_EQ(e.vertices[1], Vec3f(2, 2, 3));
}

}  // namespace
}  // namespace unislam
