//===- MeshLoaderTest.cpp - the OBJ, PLY and .serialized readers ----------===//
//
// Small files written here, into a temporary folder, pin each convention the
// readers match to Mitsuba 3 (dedup, fans, UVs, colour decoding, the
// .serialized layout) and each error's message (file name and line or
// offset). Mitsuba's own data files, where the shared checkout has them,
// must load with their known counts and plausible geometry. A generated
// 1,000,000-triangle binary PLY reports its load time.
//
//===----------------------------------------------------------------------===//

#include <luisa/render/loaders/mesh_loaders.h>

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace luisa;
using namespace luisa::render;
namespace fs = std::filesystem;

namespace {

// ---- helpers -------------------------------------------------------------

/// A fresh folder per test, removed afterwards.
class MeshLoaderTest : public ::testing::Test {
protected:
  void SetUp() override {
    const auto *info = ::testing::UnitTest::GetInstance()->current_test_info();
    _dir = fs::temp_directory_path() /
           ("luisa-mesh-loader-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(_dir);
    fs::create_directories(_dir);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(_dir, ec);
  }
  fs::path write(const std::string &name, const std::string &bytes) const {
    fs::path path = _dir / name;
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    EXPECT_TRUE(out.good()) << path;
    return path;
  }
  fs::path dir() const { return _dir; }

private:
  fs::path _dir;
};

/// Runs `load` and checks that it throws MeshLoadError whose message holds
/// every one of `parts`.
void expect_error(const std::function<void()> &load, std::initializer_list<std::string> parts) {
  try {
    load();
    ADD_FAILURE() << "no MeshLoadError; expected one mentioning '" << *parts.begin() << "'";
  } catch (const MeshLoadError &e) {
    std::string message = e.what();
    for (const std::string &part : parts)
      EXPECT_NE(message.find(part), std::string::npos)
          << "message: " << message << "\nlacks: " << part;
  }
}

void expect_vec(float3 actual, float3 expected, float tolerance = 1e-6f) {
  EXPECT_NEAR(actual.x, expected.x, tolerance);
  EXPECT_NEAR(actual.y, expected.y, tolerance);
  EXPECT_NEAR(actual.z, expected.z, tolerance);
}
void expect_vec(float2 actual, float2 expected, float tolerance = 1e-6f) {
  EXPECT_NEAR(actual.x, expected.x, tolerance);
  EXPECT_NEAR(actual.y, expected.y, tolerance);
}
void expect_triangles(const MeshData &mesh, std::initializer_list<std::array<uint, 3>> expected) {
  ASSERT_EQ(mesh.triangles.size(), expected.size());
  size_t i = 0;
  for (const auto &t : expected) {
    EXPECT_EQ(mesh.triangles[i].i0, t[0]) << "triangle " << i;
    EXPECT_EQ(mesh.triangles[i].i1, t[1]) << "triangle " << i;
    EXPECT_EQ(mesh.triangles[i].i2, t[2]) << "triangle " << i;
    ++i;
  }
}
/// Two meshes hold bit-identical arrays.
void expect_same(const MeshData &a, const MeshData &b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.uvs.size(), b.uvs.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t i = 0; i < a.positions.size(); ++i) {
    EXPECT_TRUE(a.positions[i] == b.positions[i]) << "position " << i;
    if (!a.normals.empty())
      EXPECT_TRUE(a.normals[i] == b.normals[i]) << "normal " << i;
    if (!a.uvs.empty())
      EXPECT_TRUE(a.uvs[i] == b.uvs[i]) << "uv " << i;
    if (!a.colors.empty())
      EXPECT_TRUE(a.colors[i] == b.colors[i]) << "color " << i;
  }
  for (size_t i = 0; i < a.triangles.size(); ++i) {
    EXPECT_EQ(a.triangles[i].i0, b.triangles[i].i0);
    EXPECT_EQ(a.triangles[i].i1, b.triangles[i].i1);
    EXPECT_EQ(a.triangles[i].i2, b.triangles[i].i2);
  }
}
float norm(float3 v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

struct Bounds {
  float3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
};
Bounds bounds_of(const MeshData &mesh) {
  Bounds b;
  for (float3 p : mesh.positions)
    for (size_t c = 0; c < 3; ++c) {
      b.lo[c] = std::min(b.lo[c], p[c]);
      b.hi[c] = std::max(b.hi[c], p[c]);
    }
  return b;
}
void expect_bounds(const MeshData &mesh, float3 lo, float3 hi, float tolerance) {
  Bounds b = bounds_of(mesh);
  expect_vec(b.lo, lo, tolerance);
  expect_vec(b.hi, hi, tolerance);
}
void expect_valid(const MeshData &mesh) {
  for (const auto &t : mesh.triangles) {
    ASSERT_LT(t.i0, mesh.positions.size());
    ASSERT_LT(t.i1, mesh.positions.size());
    ASSERT_LT(t.i2, mesh.positions.size());
  }
  for (float3 n : mesh.normals)
    ASSERT_NEAR(norm(n), 1.f, 1e-5f);
}

float srgb_to_linear(float x) {
  return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f);
}

// ---- OBJ -----------------------------------------------------------------

TEST_F(MeshLoaderTest, ObjQuadWithSharedNormalAndUvs) {
  auto path = write("quad.obj", "# a unit quad\n"
                                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                "vt 0 0\nvt 1 0\nvt 1 1\nvt 0.25 0.75\n"
                                "vn 0 0 2\n"
                                "f 1/1/1 2/2/1 3/3/1 4/4/1\n");
  MeshData mesh = load_obj(path);
  ASSERT_EQ(mesh.positions.size(), 4u);
  expect_triangles(mesh, {{0, 1, 2}, {0, 2, 3}});
  expect_vec(mesh.positions[2], float3{1, 1, 0});
  ASSERT_EQ(mesh.normals.size(), 4u);
  for (float3 n : mesh.normals)
    expect_vec(n, float3{0, 0, 1}); // normalized from (0, 0, 2)
  ASSERT_EQ(mesh.uvs.size(), 4u);
  // The file's UVs: flip_tex_coords is the shape plugin's to apply.
  expect_vec(mesh.uvs[0], float2{0, 0});
  expect_vec(mesh.uvs[2], float2{1, 1});
  expect_vec(mesh.uvs[3], float2{0.25f, 0.75f});
  EXPECT_TRUE(mesh.colors.empty());

  EXPECT_EQ(mesh.memory_bytes(),
            4 * sizeof(float3) * 2 + 4 * sizeof(float2) + 2 * sizeof(compute::Triangle));
}

TEST_F(MeshLoaderTest, ObjVerticesAreDistinctIndexTriples) {
  // Two triangles on the same positions: the second uses another normal,
  // so positions 1 and 3 split; the third triangle repeats triples of the
  // first and reuses their vertices. Position 5 is never used.
  auto path = write("split.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 9 9 9\n"
                                 "vn 0 0 1\nvn 0 0 -1\n"
                                 "f 1//1 2//1 3//1\n"
                                 "f 3//2 2//1 4//2\n"
                                 "f 2//1 1//1 3//2\n");
  MeshData mesh = load_obj(path);
  // First-use order: 1//1, 2//1, 3//1, 3//2, 4//2; then 3//2 again.
  ASSERT_EQ(mesh.positions.size(), 5u);
  expect_triangles(mesh, {{0, 1, 2}, {3, 1, 4}, {1, 0, 3}});
  expect_vec(mesh.positions[3], float3{0, 1, 0});
  expect_vec(mesh.normals[2], float3{0, 0, 1});
  expect_vec(mesh.normals[3], float3{0, 0, -1});
  expect_vec(mesh.positions[4], float3{1, 1, 0});
  EXPECT_TRUE(mesh.uvs.empty());

  // Equal values under different indices stay different vertices.
  auto same_values = write("same.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvt 0.5 0.5\n"
                                       "f 1/1 2/1 3/1\nf 1/2 3/1 2/1\n");
  MeshData twins = load_obj(same_values);
  EXPECT_EQ(twins.positions.size(), 4u);
  expect_triangles(twins, {{0, 1, 2}, {3, 2, 1}});
}

TEST_F(MeshLoaderTest, ObjNegativeIndicesAndPolygons) {
  auto path = write("relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 1\n"
                                    "f -3/-2 -2/-1 -1/-1\n"
                                    "v 5 5 5\nv 6 5 5\nv 6 6 5\nv 5.5 7 5\nv 5 6 5\n"
                                    "f -5 -4 -3 -2 -1\n");
  MeshData mesh = load_obj(path);
  ASSERT_EQ(mesh.positions.size(), 8u);
  // The pentagon is a fan around its first corner.
  expect_triangles(mesh, {{0, 1, 2}, {3, 4, 5}, {3, 5, 6}, {3, 6, 7}});
  expect_vec(mesh.positions[3], float3{5, 5, 5});
  expect_vec(mesh.positions[7], float3{5, 6, 5});
  // Corners without a uv get (0, 0).
  ASSERT_EQ(mesh.uvs.size(), 8u);
  expect_vec(mesh.uvs[0], float2{0, 0});
  expect_vec(mesh.uvs[2], float2{1, 1});
  expect_vec(mesh.uvs[5], float2{0, 0});
}

TEST_F(MeshLoaderTest, ObjWithoutNormalsAndIgnoredStatements) {
  auto path = write("plain.obj", "mtllib missing.mtl\r\n"
                                 "o first\r\n"
                                 "v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0 # top left\r\n"
                                 "vn 1 0 0\r\n" // defined, but no face uses it
                                 "g group\r\nusemtl red\r\ns 1\r\n"
                                 "f 1 2 3\r\n"
                                 "usemtl blue\r\n"
                                 "l 1 2\r\n"
                                 "f 1 3 4\r\n"
                                 "f 1 2\r\n"); // fewer than 3 corners: no triangle
  MeshData mesh = load_obj(path);
  ASSERT_EQ(mesh.positions.size(), 4u);
  expect_triangles(mesh, {{0, 1, 2}, {0, 2, 3}});
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.uvs.empty());
  compute_vertex_normals(mesh);
  ASSERT_EQ(mesh.normals.size(), 4u);
  for (float3 n : mesh.normals)
    expect_vec(n, float3{0, 0, 1});
}

TEST_F(MeshLoaderTest, ObjErrorsNameFileAndLine) {
  auto missing = dir() / "absent.obj";
  expect_error([&] { (void)load_obj(missing); }, {"absent.obj", "does not exist"});
  expect_error([&] { (void)load_obj(dir()); }, {"directory"});

  auto non_numeric = write("nan.obj", "v 0 0 0\nv 1 abc 3\nv 0 1 0\nf 1 2 3\n");
  expect_error([&] { (void)load_obj(non_numeric); },
               {"nan.obj", "line 2", "'abc' is not a number"});

  auto glued = write("glued.obj", "v 0 0 0\nv 1 0 0\n\n# c\nv 0 1x 0\nf 1 2 3\n");
  expect_error([&] { (void)load_obj(glued); }, {"glued.obj", "line 5", "'1x'"});

  auto short_vertex = write("short.obj", "v 0 0\n");
  expect_error([&] { (void)load_obj(short_vertex); }, {"short.obj", "line 1", "3 to 7 numbers"});

  auto out_of_range = write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n");
  expect_error([&] { (void)load_obj(out_of_range); },
               {"range.obj", "line 5", "position index 9 is out of range"});

  auto uv_range = write("uvrange.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n");
  expect_error([&] { (void)load_obj(uv_range); },
               {"uvrange.obj", "line 5", "texture coordinate index 2 is out of range"});

  auto normal_range = write("nrange.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n");
  expect_error([&] { (void)load_obj(normal_range); }, {"nrange.obj", "line 4", "normal index 1"});

  auto zero = write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  expect_error([&] { (void)load_obj(zero); }, {"zero.obj", "line 4", "index 0"});

  auto before_start = write("before.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -2 -1\n");
  expect_error([&] { (void)load_obj(before_start); },
               {"before.obj", "line 4", "-4 is out of range"});

  auto bad_corner = write("corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n");
  expect_error([&] { (void)load_obj(bad_corner); }, {"corner.obj", "line 4", "not a face corner"});

  auto huge_index = write("huge.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n");
  expect_error([&] { (void)load_obj(huge_index); }, {"huge.obj", "line 4", "99999999999"});

  auto infinite = write("inf.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_error([&] { (void)load_obj(infinite); }, {"inf.obj", "line 2", "not a finite"});

  auto empty = write("empty.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_error([&] { (void)load_obj(empty); }, {"empty.obj", "empty"});

  auto binary = write("binary.obj", std::string("v 0 0 0\nv 1\0 0 0\n", 17));
  expect_error([&] { (void)load_obj(binary); }, {"binary.obj", "line 2", "NUL"});

  auto face_comment =
      write("fcomment.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 # tinyobj fails here\n");
  expect_error([&] { (void)load_obj(face_comment); },
               {"fcomment.obj", "line 4", "'#' is not a position index"});

  auto crlf = write("crlf.obj", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 4\r\n");
  expect_error([&] { (void)load_obj(crlf); }, {"crlf.obj", "line 4", "out of range"});
}

// ---- PLY -----------------------------------------------------------------

enum class PlyFormat { Ascii, Little, Big };

/// One value of a PLY record: its type letter (as Python's struct: b B h H
/// i I q Q e f d) and its value.
struct Value {
  char type;
  double value;
};
using Record = std::vector<Value>;

template <typename T> void put(std::string &out, T value, bool big) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big != (std::endian::native == std::endian::big))
    std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

std::string ply_records(PlyFormat format, const std::vector<std::vector<Record>> &elements) {
  std::string out;
  bool big = format == PlyFormat::Big;
  for (const auto &element : elements)
    for (const Record &record : element) {
      for (size_t i = 0; i < record.size(); ++i) {
        const Value &v = record[i];
        if (format == PlyFormat::Ascii) {
          char text[64];
          if (v.type == 'f' || v.type == 'd' || v.type == 'e')
            std::snprintf(text, sizeof(text), "%.9g", v.value);
          else
            std::snprintf(text, sizeof(text), "%lld", (long long)v.value);
          out += text;
          out += i + 1 < record.size() ? " " : "\n";
          continue;
        }
        switch (v.type) {
        case 'b': put(out, int8_t(v.value), big); break;
        case 'B': put(out, uint8_t(v.value), big); break;
        case 'h': put(out, int16_t(v.value), big); break;
        case 'H': put(out, uint16_t(v.value), big); break;
        case 'i': put(out, int32_t(v.value), big); break;
        case 'I': put(out, uint32_t(v.value), big); break;
        case 'q': put(out, int64_t(v.value), big); break;
        case 'Q': put(out, uint64_t(v.value), big); break;
        case 'e': put(out, std::bit_cast<uint16_t>(half(float(v.value))), big); break;
        case 'f': put(out, float(v.value), big); break;
        case 'd': put(out, double(v.value), big); break;
        default: ADD_FAILURE() << "bad type " << v.type;
        }
      }
    }
  return out;
}

std::string ply_header(PlyFormat format, const std::string &body) {
  const char *name = format == PlyFormat::Ascii    ? "ascii"
                     : format == PlyFormat::Little ? "binary_little_endian"
                                                   : "binary_big_endian";
  return std::string("ply\nformat ") + name + " 1.0\ncomment written by MeshLoaderTest\n" + body +
         "end_header\n";
}

const char *format_name(PlyFormat f) {
  return f == PlyFormat::Ascii ? "ascii" : f == PlyFormat::Little ? "little" : "big";
}

/// A house: a unit quad and a roof triangle, with every attribute.
const std::string house_header = "element vertex 5\n"
                                 "property float x\nproperty float y\nproperty float z\n"
                                 "property float nx\nproperty float ny\nproperty float nz\n"
                                 "property float u\nproperty float v\n"
                                 "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                                 "element face 2\n"
                                 "property list uchar int vertex_indices\n";
std::vector<std::vector<Record>> house_records() {
  std::vector<Record> vertices;
  const double p[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 1.5}};
  for (int i = 0; i < 5; ++i)
    vertices.push_back({{'f', p[i][0]},
                        {'f', p[i][1]},
                        {'f', 0.0},
                        {'f', 0.0},
                        {'f', 0.0},
                        {'f', 3.0},
                        {'f', p[i][0]},
                        {'f', p[i][1] / 1.5},
                        {'B', 255.0},
                        {'B', 0.0},
                        {'B', 128.0 + i}});
  std::vector<Record> faces = {{{'B', 4}, {'i', 0}, {'i', 1}, {'i', 2}, {'i', 3}},
                               {{'B', 3}, {'i', 3}, {'i', 2}, {'i', 4}}};
  return {vertices, faces};
}

TEST_F(MeshLoaderTest, PlyAsciiAndBothBinaryOrdersAgree) {
  std::vector<MeshData> meshes;
  for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::Little, PlyFormat::Big}) {
    auto path = write(std::string("house-") + format_name(format) + ".ply",
                      ply_header(format, house_header) + ply_records(format, house_records()));
    meshes.push_back(load_ply(path));
  }
  const MeshData &mesh = meshes[0];
  ASSERT_EQ(mesh.positions.size(), 5u);
  expect_triangles(mesh, {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}});
  expect_vec(mesh.positions[4], float3{0.5f, 1.5f, 0});
  ASSERT_EQ(mesh.normals.size(), 5u);
  expect_vec(mesh.normals[1], float3{0, 0, 1}); // normalized from (0, 0, 3)
  ASSERT_EQ(mesh.uvs.size(), 5u);
  expect_vec(mesh.uvs[4], float2{0.5f, 1.f});
  ASSERT_EQ(mesh.colors.size(), 5u);
  // uchar colours: / 255, then sRGB -> linear (Mitsuba's Gamma flag).
  expect_vec(mesh.colors[2], float3{1.f, 0.f, srgb_to_linear(130.f / 255.f)});
  EXPECT_NEAR(mesh.colors[0].z, 0.2158605f, 1e-5f);
  expect_same(meshes[0], meshes[1]);
  expect_same(meshes[0], meshes[2]);
}

TEST_F(MeshLoaderTest, PlyUnknownPropertiesListsAndElementsAreSkipped) {
  const std::string header = "element vertex 3\n"
                             "property uchar flags\n"
                             "property float x\n"
                             "property list uchar float weights\n"
                             "property double y\n"
                             "property short z\n"
                             "property float confidence\n"
                             "property list int short junk\n"
                             "property float s\nproperty float t\n"
                             "element edge 2\n"
                             "property int vertex1\nproperty int vertex2\n"
                             "element face 1\n"
                             "property uchar face_flags\n"
                             "property list ushort uint vertex_index\n"
                             "property list uchar float texcoord\n"
                             "property float quality\n"
                             "element material 2\n"
                             "property list uchar uchar name\n";
  std::vector<Record> vertices = {{{'B', 7},
                                   {'f', 1.5},
                                   {'B', 2},
                                   {'f', 9},
                                   {'f', 9},
                                   {'d', 2.25},
                                   {'h', -3},
                                   {'f', 0.5},
                                   {'i', 0},
                                   {'f', 0.1},
                                   {'f', 0.2}},
                                  {{'B', 7},
                                   {'f', 2.5},
                                   {'B', 0},
                                   {'d', 3.25},
                                   {'h', 4},
                                   {'f', 0.5},
                                   {'i', 3},
                                   {'h', 1},
                                   {'h', 2},
                                   {'h', 3},
                                   {'f', 0.3},
                                   {'f', 0.4}},
                                  {{'B', 7},
                                   {'f', 3.5},
                                   {'B', 1},
                                   {'f', 9},
                                   {'d', 4.25},
                                   {'h', 5},
                                   {'f', 0.5},
                                   {'i', 1},
                                   {'h', 1},
                                   {'f', 0.5},
                                   {'f', 0.6}}};
  std::vector<Record> edges = {{{'i', 0}, {'i', 1}}, {{'i', 1}, {'i', 2}}};
  std::vector<Record> faces = {{{'B', 1},
                                {'H', 3},
                                {'I', 2},
                                {'I', 0},
                                {'I', 1},
                                {'B', 2},
                                {'f', 0},
                                {'f', 1},
                                {'f', 0.75}}};
  std::vector<Record> materials = {{{'B', 2}, {'B', 'h'}, {'B', 'i'}}, {{'B', 0}}};
  std::vector<MeshData> meshes;
  for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::Little, PlyFormat::Big}) {
    auto path = write(std::string("extra-") + format_name(format) + ".ply",
                      ply_header(format, header) +
                          ply_records(format, {vertices, edges, faces, materials}));
    meshes.push_back(load_ply(path));
  }
  const MeshData &mesh = meshes[0];
  ASSERT_EQ(mesh.positions.size(), 3u);
  expect_vec(mesh.positions[0], float3{1.5f, 2.25f, -3.f});
  expect_vec(mesh.positions[1], float3{2.5f, 3.25f, 4.f});
  expect_vec(mesh.positions[2], float3{3.5f, 4.25f, 5.f});
  expect_triangles(mesh, {{2, 0, 1}});
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.colors.empty());
  ASSERT_EQ(mesh.uvs.size(), 3u); // from s and t
  expect_vec(mesh.uvs[1], float2{0.3f, 0.4f});
  expect_same(meshes[0], meshes[1]);
  expect_same(meshes[0], meshes[2]);
}

TEST_F(MeshLoaderTest, PlyIndexTypesColoursAndUvNames) {
  // Every integer list type; float colours as they are; texture_u/v.
  const char *types[][2] = {{"uchar", "int"},    {"char", "uint"}, {"ushort", "short"},
                            {"uint8", "uint16"}, {"int", "uchar"}, {"uint", "long"}};
  auto letter_of = [&](std::string_view t) {
    if (t == "uchar" || t == "uint8")
      return 'B';
    if (t == "char")
      return 'b';
    if (t == "ushort" || t == "uint16")
      return 'H';
    if (t == "short")
      return 'h';
    if (t == "int")
      return 'i';
    if (t == "uint")
      return 'I';
    return 'q';
  };
  for (const auto &type : types) {
    std::string header = std::string("element vertex 4\n"
                                     "property float x\nproperty float y\nproperty float z\n"
                                     "property float texture_u\nproperty float texture_v\n"
                                     "property float r\nproperty float g\nproperty float b\n"
                                     "element face 1\nproperty list ") +
                         type[0] + " " + type[1] + " vertex_indices\n";
    std::vector<Record> vertices;
    for (int i = 0; i < 4; ++i)
      vertices.push_back({{'f', double(i)},
                          {'f', double(i * i)},
                          {'f', 1.0},
                          {'f', 0.25 * i},
                          {'f', 0.5},
                          {'f', 0.1 * i},
                          {'f', 0.5},
                          {'f', 2.0}});
    char c = letter_of(type[0]), ix = letter_of(type[1]);
    std::vector<Record> faces = {{{c, 4}, {ix, 3}, {ix, 0}, {ix, 1}, {ix, 2}}};
    for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::Big}) {
      auto path = write(std::string("types-") + type[0] + "-" + type[1] + ".ply",
                        ply_header(format, header) + ply_records(format, {vertices, faces}));
      MeshData mesh = load_ply(path);
      SCOPED_TRACE(std::string(type[0]) + " " + type[1] + " " + format_name(format));
      expect_triangles(mesh, {{3, 0, 1}, {3, 1, 2}});
      ASSERT_EQ(mesh.uvs.size(), 4u);
      expect_vec(mesh.uvs[2], float2{0.5f, 0.5f});
      ASSERT_EQ(mesh.colors.size(), 4u);
      expect_vec(mesh.colors[3], float3{0.3f, 0.5f, 2.f});
    }
  }
}

TEST_F(MeshLoaderTest, PlyHalfAndIntegerPositions) {
  std::string header = "element vertex 3\nproperty half x\nproperty int y\nproperty ushort z\n"
                       "property char red\nproperty char green\nproperty char blue\n"
                       "element face 1\nproperty list uchar uint vertex_index\n";
  std::vector<Record> vertices = {
      {{'e', 0.5}, {'i', -2}, {'H', 7}, {'b', 127}, {'b', 0}, {'b', 0}},
      {{'e', 1.5}, {'i', 3}, {'H', 8}, {'b', 0}, {'b', 127}, {'b', 0}},
      {{'e', -4.0}, {'i', 4}, {'H', 9}, {'b', 0}, {'b', 0}, {'b', 127}}};
  std::vector<Record> faces = {{{'B', 3}, {'I', 0}, {'I', 1}, {'I', 2}}};
  for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::Little}) {
    auto path =
        write("half.ply", ply_header(format, header) + ply_records(format, {vertices, faces}));
    MeshData mesh = load_ply(path);
    expect_vec(mesh.positions[0], float3{0.5f, -2.f, 7.f});
    expect_vec(mesh.positions[2], float3{-4.f, 4.f, 9.f});
    expect_vec(mesh.colors[1], float3{0.f, 1.f, 0.f});
  }
}

TEST_F(MeshLoaderTest, PlyErrorsNameFileAndPosition) {
  auto house = ply_records(PlyFormat::Little, house_records());
  expect_error([&] { (void)load_ply(dir() / "absent.ply"); }, {"absent.ply", "does not exist"});

  auto not_ply = write("text.ply", "solid cube\n");
  expect_error([&] { (void)load_ply(not_ply); }, {"text.ply", "line 1", "not a PLY file"});

  auto bad_format = write("format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  expect_error([&] { (void)load_ply(bad_format); },
               {"format.ply", "line 2", "binary_middle_endian"});

  auto bad_type = write("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\n"
                                    "end_header\n1\n");
  expect_error([&] { (void)load_ply(bad_type); },
               {"type.ply", "line 4", "unknown property type 'flot'"});

  auto bad_count = write("count.ply", "ply\nformat ascii 1.0\nelement vertex many\nend_header\n");
  expect_error([&] { (void)load_ply(bad_count); }, {"count.ply", "line 3", "'many'"});

  auto no_end = write("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  expect_error([&] { (void)load_ply(no_end); }, {"noend.ply", "end_header"});

  auto keyword = write("keyword.ply", "ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n");
  expect_error([&] { (void)load_ply(keyword); }, {"keyword.ply", "line 3", "elemnt"});

  // Truncated binary data: cut inside the second face.
  std::string header = ply_header(PlyFormat::Little, house_header);
  auto truncated = write("truncated.ply", header + house.substr(0, house.size() - 5));
  size_t vertex_bytes = 5 * (8 * 4 + 3);
  size_t face1 = header.size() + vertex_bytes + 17;
  expect_error(
      [&] { (void)load_ply(truncated); },
      {"truncated.ply", "byte offset " + std::to_string(face1), "(face 1)", "ends inside"});

  auto vertices_cut = write("cut.ply", header + house.substr(0, 40));
  expect_error([&] { (void)load_ply(vertices_cut); }, {"cut.ply", "ends inside element 'vertex'"});

  // An index past the vertex count, binary and ASCII.
  auto records = house_records();
  records[1][1][3].value = 5;
  auto bad_index = write("index.ply", header + ply_records(PlyFormat::Little, records));
  expect_error([&] { (void)load_ply(bad_index); },
               {"index.ply", "byte offset " + std::to_string(face1), "(face 1)",
                "vertex index 5 is out of range", "5 vertices"});
  std::string ascii_header = ply_header(PlyFormat::Ascii, house_header);
  auto bad_ascii_index =
      write("index-ascii.ply", ascii_header + ply_records(PlyFormat::Ascii, records));
  size_t face1_line = 3 + 14 + 1 + 5 + 2; // 18 header lines, 5 vertices, face 0, face 1
  expect_error(
      [&] { (void)load_ply(bad_ascii_index); },
      {"index-ascii.ply", "line " + std::to_string(face1_line), "(face 1)", "out of range"});

  records = house_records();
  records[1][1][0] = {'b', -1}; // a negative count in a char-typed list
  std::string signed_header =
      ply_header(PlyFormat::Little, house_header.substr(0, house_header.rfind("property")) +
                                        "property list char int vertex_indices\n");
  auto negative = write("negative.ply", signed_header + ply_records(PlyFormat::Little, records));
  expect_error([&] { (void)load_ply(negative); }, {"negative.ply", "(face 1)", "negative length"});

  // ASCII: a word where a number belongs; a value out of its type's range.
  std::string text = ply_records(PlyFormat::Ascii, house_records());
  std::string garbled = text;
  garbled.replace(garbled.find("0.5"), 3, "abc");
  auto word = write("word.ply", ascii_header + garbled);
  expect_error([&] { (void)load_ply(word); },
               {"word.ply", "line 23", "'abc' is not a number", "property 'x' of vertex 4"});
  std::string wide = text;
  wide.replace(wide.find("255"), 3, "256");
  auto range = write("range.ply", ascii_header + wide);
  expect_error([&] { (void)load_ply(range); }, {"range.ply", "line 19", "'256'", "range"});
  auto short_ascii = write("short.ply", ascii_header + text.substr(0, text.size() - 4));
  expect_error([&] { (void)load_ply(short_ascii); },
               {"short.ply", "line 25", "ends inside face 1"});
  auto trailing_ascii = write("trailing-ascii.ply", ascii_header + text + "7\n");
  expect_error([&] { (void)load_ply(trailing_ascii); },
               {"trailing-ascii.ply", "line 26", "after the last element"});
  auto trailing = write("trailing.ply", header + house + "xyz");
  expect_error(
      [&] { (void)load_ply(trailing); },
      {"trailing.ply", "byte offset " + std::to_string(header.size() + house.size()), "3 bytes"});

  auto no_faces =
      write("nofaces.ply", ply_header(PlyFormat::Ascii,
                                      "element vertex 1\nproperty float x\n"
                                      "property float y\nproperty float z\n"
                                      "element face 0\nproperty list uchar int vertex_indices\n") +
                               "0 0 0\n");
  expect_error([&] { (void)load_ply(no_faces); }, {"nofaces.ply", "empty"});
  auto no_vertices = write(
      "novertices.ply", ply_header(PlyFormat::Ascii, "element vertex 0\nproperty float x\n"
                                                     "property float y\nproperty float z\n"
                                                     "element face 1\n"
                                                     "property list uchar int vertex_indices\n") +
                            "3 0 1 2\n");
  expect_error(
      [&] { (void)load_ply(no_vertices); },
      {"novertices.ply", "line 11 (face 0)", "vertex index 0 is out of range", "0 vertices"});
  auto no_z =
      write("noz.ply", ply_header(PlyFormat::Ascii,
                                  "element vertex 1\nproperty float x\nproperty float y\n"
                                  "element face 0\nproperty list uchar int vertex_indices\n") +
                           "0 0\n");
  expect_error([&] { (void)load_ply(no_z); }, {"noz.ply", "x, y, z"});
  auto huge =
      write("huge.ply", ply_header(PlyFormat::Little,
                                   "element vertex 4000000000\nproperty float x\n"
                                   "property float y\nproperty float z\n"
                                   "element face 1\nproperty list uchar int vertex_indices\n"));
  expect_error([&] { (void)load_ply(huge); }, {"huge.ply", "ends inside element 'vertex'"});
  auto nan = write(
      "nan.ply", ply_header(PlyFormat::Ascii, house_header) + [&] {
        std::string t = text;
        t.replace(t.find("0.5"), 3, "nan");
        return t;
      }());
  expect_error([&] { (void)load_ply(nan); }, {"nan.ply", "line 23", "(vertex 4)", "not finite"});
}

// ---- .serialized ---------------------------------------------------------

struct SerializedShape {
  std::vector<std::array<double, 3>> positions, normals, colors;
  std::vector<std::array<double, 2>> uvs;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::string name;
  bool doubles = false;
  uint32_t extra_flags = 0;
  uint64_t claimed_vertices = 0; // 0: the real count
};

std::string serialized_payload(const SerializedShape &s, uint16_t version) {
  std::string raw;
  uint32_t flags = (s.normals.empty() ? 0 : 0x1) | (s.uvs.empty() ? 0 : 0x2) |
                   (s.colors.empty() ? 0 : 0x8) | (s.doubles ? 0x2000 : 0x1000) | s.extra_flags;
  put(raw, flags, false);
  if (version == 4) {
    raw += s.name;
    raw += '\0';
  }
  put(raw, uint64_t(s.claimed_vertices ? s.claimed_vertices : s.positions.size()), false);
  put(raw, uint64_t(s.triangles.size()), false);
  auto values = [&](const auto &array) {
    for (const auto &v : array)
      for (double x : v) {
        if (s.doubles)
          put(raw, x, false);
        else
          put(raw, float(x), false);
      }
  };
  values(s.positions);
  values(s.normals);
  values(s.uvs);
  values(s.colors);
  for (const auto &t : s.triangles)
    for (uint32_t i : t)
      put(raw, i, false);
  return raw;
}

std::string serialized_file(const std::vector<SerializedShape> &shapes, uint16_t version) {
  std::string file;
  std::vector<uint64_t> offsets;
  for (const SerializedShape &s : shapes) {
    offsets.push_back(file.size());
    put(file, uint16_t(0x041C), false);
    put(file, version, false);
    std::string raw = serialized_payload(s, version);
    uLongf size = compressBound(uLong(raw.size()));
    std::string packed(size, '\0');
    EXPECT_EQ(compress2(reinterpret_cast<Bytef *>(packed.data()), &size,
                        reinterpret_cast<const Bytef *>(raw.data()), uLong(raw.size()), 6),
              Z_OK);
    file.append(packed.data(), size);
  }
  for (uint64_t offset : offsets) {
    if (version == 4)
      put(file, offset, false);
    else
      put(file, uint32_t(offset), false);
  }
  put(file, uint32_t(shapes.size()), false);
  return file;
}

std::vector<SerializedShape> three_shapes() {
  SerializedShape plane;
  plane.name = "plane";
  plane.positions = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  plane.normals = {{0, 0, 5}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  plane.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  plane.triangles = {{0, 1, 2}, {0, 2, 3}};
  SerializedShape tetra;
  tetra.name = "tetrahedron";
  tetra.doubles = true;
  tetra.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1.0000000001}};
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  SerializedShape colored;
  colored.name = "colored";
  colored.extra_flags = 0x0010; // face normals
  colored.positions = {{-1, -1, 3}, {1, -1, 3}, {0, 1, 3}};
  colored.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 0.25}};
  colored.triangles = {{0, 1, 2}};
  return {plane, tetra, colored};
}

TEST_F(MeshLoaderTest, SerializedVersions3And4AllShapes) {
  for (uint16_t version : {uint16_t(3), uint16_t(4)}) {
    SCOPED_TRACE("version " + std::to_string(version));
    auto path = write("shapes-v" + std::to_string(version) + ".serialized",
                      serialized_file(three_shapes(), version));
    EXPECT_EQ(serialized_shape_count(path), 3u);

    MeshData plane = load_serialized(path);
    ASSERT_EQ(plane.positions.size(), 4u);
    expect_triangles(plane, {{0, 1, 2}, {0, 2, 3}});
    expect_vec(plane.positions[2], float3{2, 2, 0});
    ASSERT_EQ(plane.normals.size(), 4u);
    expect_vec(plane.normals[0], float3{0, 0, 1}); // normalized from (0, 0, 5)
    ASSERT_EQ(plane.uvs.size(), 4u);
    expect_vec(plane.uvs[3], float2{0, 1}); // not flipped
    EXPECT_TRUE(plane.colors.empty());
    EXPECT_EQ(plane.name, version == 4 ? "plane" : "");
    EXPECT_FALSE(plane.face_normals_hint);

    MeshData tetra = load_serialized(path, 1);
    ASSERT_EQ(tetra.positions.size(), 4u);
    EXPECT_TRUE(tetra.normals.empty());
    EXPECT_TRUE(tetra.uvs.empty());
    EXPECT_EQ(tetra.positions[3].z, float(1.0000000001)); // read as double
    expect_triangles(tetra, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
    EXPECT_EQ(tetra.name, version == 4 ? "tetrahedron" : "");

    MeshData colored = load_serialized(path, 2);
    ASSERT_EQ(colored.colors.size(), 3u);
    expect_vec(colored.colors[2], float3{0, 0, 0.25f});
    EXPECT_TRUE(colored.face_normals_hint);
    expect_triangles(colored, {{0, 1, 2}});

    expect_error([&] { (void)load_serialized(path, 3); },
                 {path.filename().string(), "shape index 3 is past the file's 3 shapes"});
  }
}

TEST_F(MeshLoaderTest, SerializedErrorsNameFileAndOffset) {
  std::string good = serialized_file(three_shapes(), 4);
  expect_error([&] { (void)load_serialized(dir() / "absent.serialized"); },
               {"absent.serialized", "does not exist"});

  std::string magic = good;
  magic[0] = 'X';
  auto bad_magic = write("magic.serialized", magic);
  expect_error([&] { (void)load_serialized(bad_magic); },
               {"magic.serialized", "byte offset 0", "0x041C"});

  std::string version = good;
  version[2] = 9;
  auto bad_version = write("version.serialized", version);
  expect_error([&] { (void)load_serialized(bad_version); }, {"version.serialized", "version 9"});

  std::string stream = good;
  stream[4] = 0; // the zlib header
  auto bad_stream = write("zlib.serialized", stream);
  expect_error([&] { (void)load_serialized(bad_stream); },
               {"zlib.serialized", "shape 0 at byte offset 0", "zlib stream is corrupt"});

  auto truncated = write("truncated.serialized", good.substr(0, 30));
  expect_error([&] { (void)load_serialized(truncated); },
               {"truncated.serialized", "shape 0", "file ends"});

  auto shapes = three_shapes();
  shapes[0].triangles[1][2] = 4;
  auto bad_index = write("index.serialized", serialized_file(shapes, 3));
  expect_error([&] { (void)load_serialized(bad_index); },
               {"index.serialized", "shape 0", "triangle 1", "vertex index 4 is out of range"});

  shapes = three_shapes();
  shapes[1].triangles.clear();
  auto empty = write("empty.serialized", serialized_file(shapes, 4));
  expect_error([&] { (void)load_serialized(empty, 1); },
               {"empty.serialized", "shape 1 at byte offset", "empty"});

  shapes = three_shapes();
  shapes[0].claimed_vertices = uint64_t(1) << 31;
  auto huge = write("huge.serialized", serialized_file(shapes, 4));
  expect_error([&] { (void)load_serialized(huge); },
               {"huge.serialized", "more data than the file holds"});

  std::string dictionary = good;
  dictionary[dictionary.size() - 4] = 100; // 100 shapes
  auto bad_dictionary = write("dictionary.serialized", dictionary);
  expect_error([&] { (void)load_serialized(bad_dictionary, 1); },
               {"dictionary.serialized", "malformed"});

  std::string offset = good;
  offset[offset.size() - 4 - 8 * 2] = char(0xff); // shape 1 starts inside nowhere useful
  offset[offset.size() - 4 - 8 * 2 + 4] = 1;
  auto bad_offset = write("offset.serialized", offset);
  expect_error([&] { (void)load_serialized(bad_offset, 1); },
               {"offset.serialized", "outside the shape data"});
}

// ---- shared data (Mitsuba's test scenes) ----------------------------------

fs::path mitsuba_data() { return fs::path(LUISA_MITSUBA_DATA_DIR); }

#define REQUIRE_MITSUBA_DATA()                                                                     \
  do {                                                                                             \
    if (!fs::is_directory(mitsuba_data() / "common" / "meshes"))                                   \
      GTEST_SKIP() << "Mitsuba data not found at " << mitsuba_data();                              \
  } while (0)

TEST(MitsubaData, PlyMeshes) {
  REQUIRE_MITSUBA_DATA();
  fs::path meshes = mitsuba_data() / "common" / "meshes";
  struct Expected {
    const char *name;
    size_t vertices, triangles;
    float3 lo, hi;
  } expected[] = {
      {"teapot.ply", 1177, 2256, {-3.f, -2.f, 0.f}, {3.42963f, 2.f, 3.15f}},
      {"bunny_lowres.ply",
       453,
       948,
       {-0.0931466f, 0.0336204f, -0.056644f},
       {0.0581591f, 0.181897f, 0.0578008f}},
      {"sphere.ply", 422, 840, {-126.f, -127.f, -127.f}, {125.f, 126.f, 127.f}},
  };
  for (const Expected &e : expected) {
    SCOPED_TRACE(e.name);
    MeshData mesh = load_ply(meshes / e.name);
    EXPECT_EQ(mesh.positions.size(), e.vertices);
    EXPECT_EQ(mesh.triangles.size(), e.triangles);
    EXPECT_TRUE(mesh.normals.empty());
    EXPECT_TRUE(mesh.uvs.empty());
    expect_bounds(mesh, e.lo, e.hi, 1e-5f);
    compute_vertex_normals(mesh);
    ASSERT_EQ(mesh.normals.size(), e.vertices);
    expect_valid(mesh);
  }
}

TEST(MitsubaData, ObjMeshes) {
  REQUIRE_MITSUBA_DATA();
  fs::path meshes = mitsuba_data() / "common" / "meshes";
  MeshData sphere = load_obj(meshes / "sphere.obj");
  EXPECT_EQ(sphere.positions.size(), 16639u); // distinct index triples
  EXPECT_EQ(sphere.triangles.size(), 32512u);
  EXPECT_EQ(sphere.normals.size(), 16639u);
  EXPECT_EQ(sphere.uvs.size(), 16639u);
  expect_bounds(sphere, float3{-1, -1, -1}, float3{1, 1, 1}, 1e-5f);
  expect_valid(sphere);
  for (size_t i = 0; i < sphere.positions.size(); i += 97) // a sphere's normal is its position
    expect_vec(sphere.normals[i], sphere.positions[i] * (1.f / norm(sphere.positions[i])), 0.02f);

  MeshData rectangle = load_obj(meshes / "rectangle.obj");
  ASSERT_EQ(rectangle.positions.size(), 4u);
  expect_triangles(rectangle, {{0, 1, 2}, {0, 3, 1}});
  expect_vec(rectangle.positions[0], float3{1, -1, 0}); // "f 2/1 ...": position 2 first
  expect_vec(rectangle.uvs[0], float2{1, 1});           // vt 1
  expect_vec(rectangle.uvs[1], float2{0, 0});           // vt 2

  struct Expected {
    const char *name;
    size_t vertices, triangles;
    bool normals;
  } cbox[] = {{"back.obj", 4, 2, false},      {"ceiling.obj", 8, 4, false},
              {"floor.obj", 4, 2, false},     {"greenwall.obj", 4, 2, false},
              {"largebox.obj", 24, 12, true}, {"luminaire.obj", 4, 2, false},
              {"redwall.obj", 4, 2, false},   {"smallbox.obj", 24, 12, true}};
  for (const Expected &e : cbox) {
    SCOPED_TRACE(e.name);
    MeshData mesh = load_obj(meshes / "cbox" / e.name);
    EXPECT_EQ(mesh.positions.size(), e.vertices);
    EXPECT_EQ(mesh.triangles.size(), e.triangles);
    EXPECT_EQ(mesh.normals.empty(), !e.normals);
    expect_valid(mesh);
    Bounds b = bounds_of(mesh);
    for (size_t c = 0; c < 3; ++c) { // inside the 556 x 549 x 560 box
      EXPECT_GE(b.lo[c], -1e-3f);
      EXPECT_LE(b.hi[c], 560.f);
    }
  }
  MeshData luminaire = load_obj(meshes / "cbox" / "luminaire.obj");
  compute_vertex_normals(luminaire);
  expect_vec(luminaire.normals[0], float3{0, -1, 0}); // the light faces down
}

TEST(MitsubaData, MatpreviewSerialized) {
  REQUIRE_MITSUBA_DATA();
  fs::path path = mitsuba_data() / "common" / "meshes" / "matpreview.serialized";
  ASSERT_EQ(serialized_shape_count(path), 3u);
  struct Expected {
    size_t vertices, triangles;
    float3 lo, hi;
  } expected[] = {
      {289, 512, {-1.0024270f, -1.f, 0.f}, {1.1313550f, 0.6228086f, 1.2964400f}},
      {2078, 3936, {-0.9272718f, -0.9272718f, -0.0311116f}, {0.9272718f, 0.9272718f, 1.6868670f}},
      {29439, 57152, {-1.2199430f, -1.2199430f, -1.1764950f}, {1.0030210f, 1.2199430f, 1.0131640f}},
  };
  for (uint32_t k = 0; k < 3; ++k) {
    SCOPED_TRACE("shape " + std::to_string(k));
    MeshData mesh = load_serialized(path, k);
    EXPECT_EQ(mesh.positions.size(), expected[k].vertices);
    EXPECT_EQ(mesh.triangles.size(), expected[k].triangles);
    EXPECT_EQ(mesh.normals.size(), expected[k].vertices);
    EXPECT_EQ(mesh.uvs.size(), expected[k].vertices);
    EXPECT_TRUE(mesh.colors.empty());
    EXPECT_TRUE(mesh.name.empty()); // version 3 stores no names
    expect_bounds(mesh, expected[k].lo, expected[k].hi, 1e-5f);
    expect_valid(mesh);
  }
  expect_error([&] { (void)load_serialized(path, 3); },
               {"matpreview.serialized", "past the file's 3 shapes"});
}

// ---- vertex normals ----------------------------------------------------------

TEST(VertexNormals, AngleWeightedAsMitsuba) {
  MeshData mesh;
  // At the origin: a right angle of a +z-facing triangle and a 45° angle of
  // a +x-facing one. Angle weights give (π/2, 0, π/4)-proportional sums,
  // area weights (equal areas) would give (1, 0, 1).
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 1}, {5, 5, 5}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 1, 2}}; // the last is degenerate
  compute_vertex_normals(mesh);
  ASSERT_EQ(mesh.normals.size(), 5u);
  expect_vec(mesh.normals[0], float3{1, 0, 2} * (1.f / std::sqrt(5.f)), 1e-6f);
  expect_vec(mesh.normals[1], float3{0, 0, 1});
  expect_vec(mesh.normals[3], float3{1, 0, 0});
  expect_vec(mesh.normals[4], float3{1, 0, 0}); // no face: Mitsuba's placeholder
  // Vertex 2: the right triangle's 45° and the other's 45° (at (0,1,0)
  // between (0,-1,0) and (0,0,1): 90°).
  expect_vec(mesh.normals[2], float3{2, 0, 1} * (1.f / std::sqrt(5.f)), 1e-6f);

  MeshData bad;
  bad.positions = {{0, 0, 0}};
  bad.triangles = {{0, 0, 1}};
  EXPECT_THROW(compute_vertex_normals(bad), MeshLoadError);
}

// ---- robustness ------------------------------------------------------------

/// Every prefix of a file and many single-byte corruptions load or throw
/// MeshLoadError; none crashes (the tests run under the sanitizers in CI).
TEST_F(MeshLoaderTest, DamagedFilesNeverCrash) {
  std::mt19937 random(12345);
  auto damage = [&](const std::string &name, const std::string &good,
                    const std::function<void(const fs::path &)> &load) {
    fs::path path = dir() / name;
    auto attempt = [&](const std::string &bytes) {
      // A fresh file each time: ext4 flushes a truncated-and-rewritten one.
      fs::remove(path);
      std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
      try {
        load(path);
      } catch (const MeshLoadError &) {
      }
    };
    for (size_t n = 0; n < good.size(); n += std::max<size_t>(1, good.size() / 300))
      attempt(good.substr(0, n));
    for (int i = 0; i < 300; ++i) {
      std::string bytes = good;
      bytes[random() % bytes.size()] = char(random());
      attempt(bytes);
    }
  };
  for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::Little, PlyFormat::Big})
    damage(std::string("damaged-") + format_name(format) + ".ply",
           ply_header(format, house_header) + ply_records(format, house_records()),
           [](const fs::path &p) { (void)load_ply(p); });
  damage("damaged.serialized", serialized_file(three_shapes(), 4), [](const fs::path &p) {
    for (uint32_t k = 0; k < 4; ++k)
      try {
        (void)load_serialized(p, k);
      } catch (const MeshLoadError &) {
      }
  });
  damage("damaged.obj",
         "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -1 -2 -3\n",
         [](const fs::path &p) { (void)load_obj(p); });
}

// ---- a large binary PLY -------------------------------------------------------

TEST_F(MeshLoaderTest, MillionTriangleBinaryPly) {
  constexpr uint32_t nx = 1000, ny = 500; // quads; 2 triangles each
  constexpr uint32_t vx = nx + 1, vy = ny + 1;
  std::string file =
      ply_header(PlyFormat::Little, "element vertex " + std::to_string(vx * vy) +
                                        "\nproperty float x\nproperty float y\nproperty float z\n"
                                        "property float nx\nproperty float ny\nproperty float nz\n"
                                        "property float u\nproperty float v\n"
                                        "element face " +
                                        std::to_string(2 * nx * ny) +
                                        "\nproperty list uchar int vertex_indices\n");
  file.reserve(file.size() + size_t(vx) * vy * 32 + size_t(nx) * ny * 26);
  for (uint32_t j = 0; j < vy; ++j)
    for (uint32_t i = 0; i < vx; ++i) {
      float rec[8] = {float(i),      float(j),     0.001f * float((i * 7 + j * 13) % 100), 0, 0, 1,
                      float(i) / nx, float(j) / ny};
      file.append(reinterpret_cast<const char *>(rec), sizeof(rec));
    }
  auto vertex = [&](uint32_t i, uint32_t j) { return int32_t(j * vx + i); };
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) {
      int32_t a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1),
              d = vertex(i, j + 1);
      for (const std::array<int32_t, 3> &t : {std::array{a, b, c}, std::array{a, c, d}}) {
        file.push_back(char(3));
        file.append(reinterpret_cast<const char *>(t.data()), 12);
      }
    }
  auto path = write("million.ply", file);
  size_t file_bytes = file.size();
  file.clear();
  file.shrink_to_fit();

  auto start = std::chrono::steady_clock::now();
  MeshData mesh = load_ply(path);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ timing   ] 1,000,000-triangle binary PLY (%.1f MB): loaded in %.1f ms, "
              "MeshData::memory_bytes() = %zu (%.1f MB)\n",
              file_bytes / 1e6, seconds * 1e3, mesh.memory_bytes(), mesh.memory_bytes() / 1e6);
  RecordProperty("load_ms", std::to_string(seconds * 1e3));
  RecordProperty("memory_bytes", std::to_string(mesh.memory_bytes()));

  ASSERT_EQ(mesh.positions.size(), size_t(vx) * vy);
  ASSERT_EQ(mesh.triangles.size(), size_t(2) * nx * ny);
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  ASSERT_EQ(mesh.uvs.size(), mesh.positions.size());
  EXPECT_EQ(mesh.memory_bytes(), size_t(vx) * vy * (16 + 16 + 8) + size_t(2) * nx * ny * 12);
  size_t wrong = 0;
  for (uint32_t j = 0; j < vy; ++j)
    for (uint32_t i = 0; i < vx; ++i) {
      size_t k = size_t(j) * vx + i;
      wrong += !(mesh.positions[k] ==
                 float3{float(i), float(j), 0.001f * float((i * 7 + j * 13) % 100)});
      wrong += !(mesh.uvs[k] == float2{float(i) / nx, float(j) / ny});
      wrong += !(mesh.normals[k] == float3{0, 0, 1});
    }
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) {
      const compute::Triangle &t0 = mesh.triangles[2 * (size_t(j) * nx + i)];
      const compute::Triangle &t1 = mesh.triangles[2 * (size_t(j) * nx + i) + 1];
      uint a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1), d = vertex(i, j + 1);
      wrong += t0.i0 != a || t0.i1 != b || t0.i2 != c;
      wrong += t1.i0 != a || t1.i1 != c || t1.i2 != d;
    }
  EXPECT_EQ(wrong, 0u);

  mesh.normals.clear();
  start = std::chrono::steady_clock::now();
  compute_vertex_normals(mesh);
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ timing   ] compute_vertex_normals on it: %.1f ms\n", seconds * 1e3);
  expect_valid(mesh);
}

} // namespace
