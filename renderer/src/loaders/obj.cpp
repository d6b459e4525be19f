//===- obj.cpp - Wavefront OBJ meshes through tinyobjloader ---------------===//
//
// tinyobjloader (Debian libtinyobjloader-dev) parses the file. It accepts
// much silently — "v 1 abc 3" reads as (1, 0, 3), "1x" as 1, an index past
// the end as a later out-of-bounds read, a relative index before the first
// vertex as a negative one — and it reports no line for most of that, so a
// checking pass over the same bytes runs first: it rejects what tinyobj
// would misread, with the line at fault, and records each polygon's size
// (tinyobj keeps sizes in an unsigned char).
//
// Matched to Mitsuba 3's `obj` plugin (src/shapes/obj.cpp, v3.x releases):
//  - `v`, `vn`, `vt` and `f` are read; every other statement (groups,
//    materials, smoothing, lines, points) is ignored and all faces form one
//    mesh. Vertex colours after `v x y z` are ignored, as Mitsuba does.
//  - A vertex is one distinct (position, uv, normal) index triple; vertices
//    are numbered in the order the face corners first use them, so positions
//    no face uses are dropped. Equal values under different indices stay
//    separate vertices.
//  - Polygons are fans around their first corner: (c0, c1, c2), (c0, c2,
//    c3), ...; a face of fewer than three corners makes no triangle.
//    Degenerate triangles are kept (they get no area and no normal weight).
//  - UVs are the file's; Mitsuba's `flip_tex_coords` (v -> 1 - v, default
//    true for OBJ, "for consistency with Mitsuba 1") is the shape plugin's to
//    apply. A corner without a uv gets (0, 0).
//  - Normals are normalized (a zero normal stays zero). A corner without a
//    normal gets (0, 0, 0) when other corners have one; when no corner has a
//    normal the mesh has none and the shape computes them.
//  - Non-finite positions and normals are errors, as in Mitsuba.
//  - A `#` after the numbers of `v`, `vn` or `vt` starts a comment, as
//    Mitsuba's strtof loop implies; after face corners it is an error (it
//    is one to tinyobj; Mitsuba stops reading the face there).
// Where we differ, deliberately:
//  - Negative (relative) indices are resolved as the OBJ specification says
//    (-1 is the last element defined so far); Mitsuba's strtoul reads them
//    as huge indices and rejects the file.
//  - An index must refer to an element defined before the face (the
//    specification's rule; Mitsuba 3.9 allowed forward uv and normal refs).
//  - `vn` lines that no face uses give a mesh without normals (computed by
//    the shape), as on Mitsuba's master; 3.9 kept all-zero normals then.
//  - Mitsuba's unreleased mesh rewrite (after v3.9.1) welds corners by value
//    and splits them by UV orientation; with the same positions, normals and
//    uvs per triangle corner the images are identical.
//
//===----------------------------------------------------------------------===//

#include "mesh_io_common.h"

#include <tiny_obj_loader.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <streambuf>
#include <string>
#include <vector>

namespace luisa::render {

namespace {

using mesh_io::fail;

std::string line_at(size_t line) { return "line " + std::to_string(line); }

bool is_blank(char c) noexcept { return c == ' ' || c == '\t'; }

/// What the checking pass learns: each polygon's corner count, in file order.
struct ObjCheck {
  std::vector<uint32_t> face_sizes;
  size_t corner_count = 0;
};

/// The checking pass: lines split as tinyobj splits them (\n, \r\n or \r).
class ObjChecker {
public:
  ObjChecker(const std::filesystem::path &path, const mesh_io::FileBytes &file)
      : _path(path), _file(file) {}

  ObjCheck run() {
    const char *p = _file.begin(), *end = _file.end();
    while (p < end) {
      ++_line;
      const char *eol = p;
      while (eol < end && *eol != '\n' && *eol != '\r' && *eol != '\0')
        ++eol;
      if (eol < end && *eol == '\0')
        error("the file holds a NUL byte (is it an OBJ file?)");
      check_line(std::string_view(p, eol - p));
      p = eol;
      if (p < end && *p == '\r' && p + 1 < end && p[1] == '\n')
        p += 2;
      else if (p < end)
        ++p;
    }
    return std::move(_check);
  }

private:
  [[noreturn]] void error(std::string_view what) const { fail(_path, line_at(_line), what); }

  /// The line's blank-separated tokens, in a vector reused from line to
  /// line; with `comments`, up to a token that starts with '#' (tinyobj
  /// stops reading numbers there too, where it has read enough).
  const std::vector<std::string_view> &split(std::string_view s, bool comments) {
    std::vector<std::string_view> &tokens = _tokens;
    tokens.clear();
    size_t i = 0;
    while (i < s.size()) {
      while (i < s.size() && is_blank(s[i]))
        ++i;
      size_t j = i;
      while (j < s.size() && !is_blank(s[j]))
        ++j;
      if (j > i) {
        if (comments && s[i] == '#')
          break;
        tokens.push_back(s.substr(i, j - i));
      }
      i = j;
    }
    return tokens;
  }

  /// The subset of tinyobj's number grammar it parses whole:
  /// [+-] (digits [. digits*] | . digits) [(e|E) [+-] digits].
  static bool is_obj_number(std::string_view t) noexcept {
    size_t i = 0, n = t.size();
    auto digits = [&] {
      size_t start = i;
      while (i < n && t[i] >= '0' && t[i] <= '9')
        ++i;
      return i - start;
    };
    if (i < n && (t[i] == '+' || t[i] == '-'))
      ++i;
    size_t mantissa = digits();
    if (i < n && t[i] == '.') {
      ++i;
      mantissa += digits();
    }
    if (mantissa == 0)
      return false;
    if (i < n && (t[i] == 'e' || t[i] == 'E')) {
      ++i;
      if (i < n && (t[i] == '+' || t[i] == '-'))
        ++i;
      if (digits() == 0)
        return false;
    }
    return i == n;
  }

  void check_numbers(std::string_view keyword, const std::vector<std::string_view> &tokens,
                     size_t min, size_t max) const {
    size_t count = tokens.size() - 1;
    if (count < min || count > max) {
      std::string expected =
          min == max ? std::to_string(min) : std::to_string(min) + " to " + std::to_string(max);
      error("'" + std::string(keyword) + "' takes " + expected + " numbers, found " +
            std::to_string(count));
    }
    for (size_t i = 1; i < tokens.size(); ++i) {
      std::string_view t = tokens[i];
      if (!is_obj_number(t))
        error("'" + std::string(t) + "' is not a number");
      // The value itself is tinyobj's to compute; here only its range,
      // which only an exponent or a long number can exceed.
      if (t.size() < 30 && t.find_first_of("eE") == std::string_view::npos)
        continue;
      double value = 0.0;
      std::string_view digits = t[0] == '+' ? t.substr(1) : t;
      auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
      if (ec != std::errc() || !(std::fabs(value) <= std::numeric_limits<float>::max()))
        error("'" + std::string(t) + "' is not a finite single-precision number");
    }
  }

  /// One index of a corner: 1-based, or negative counting back from the
  /// last element defined so far; `defined` is that count.
  void check_index(std::string_view t, size_t defined, const char *what) const {
    std::string_view digits = !t.empty() && t[0] == '+' ? t.substr(1) : t;
    long long value = 0;
    auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || ec != std::errc() || ptr != digits.data() + digits.size() ||
        value > std::numeric_limits<int>::max() || value < std::numeric_limits<int>::min())
      error("'" + std::string(t) + "' is not a " + what + " index");
    if (value == 0)
      error(std::string(what) + " index 0 (OBJ indices start at 1)");
    long long resolved = value > 0 ? value - 1 : (long long)defined + value;
    if (resolved < 0 || resolved >= (long long)defined)
      error(std::string(what) + " index " + std::to_string(value) + " is out of range (" +
            std::to_string(defined) + " defined so far)");
  }

  void check_corner(std::string_view corner) const {
    // v, v/vt, v//vn or v/vt/vn.
    std::string_view part[3];
    size_t parts = 0, start = 0;
    for (size_t i = 0; i <= corner.size(); ++i) {
      if (i == corner.size() || corner[i] == '/') {
        if (parts == 3)
          error("'" + std::string(corner) + "' is not a face corner (v, v/vt, v//vn or v/vt/vn)");
        part[parts++] = corner.substr(start, i - start);
        start = i + 1;
      }
    }
    if (part[0].empty() || (parts == 2 && part[1].empty()) || (parts == 3 && part[2].empty()))
      error("'" + std::string(corner) + "' is not a face corner (v, v/vt, v//vn or v/vt/vn)");
    check_index(part[0], _positions, "position");
    if (parts >= 2 && !part[1].empty())
      check_index(part[1], _uvs, "texture coordinate");
    if (parts == 3)
      check_index(part[2], _normals, "normal");
  }

  void check_line(std::string_view line) {
    size_t first = 0;
    while (first < line.size() && is_blank(line[first]))
      ++first;
    if (first == line.size() || line[first] == '#')
      return;
    // tinyobj recognises a statement by its keyword and a blank after it.
    std::string_view rest = line.substr(first);
    auto keyword = [&](std::string_view k) {
      return rest.size() > k.size() && rest.substr(0, k.size()) == k && is_blank(rest[k.size()]);
    };
    if (keyword("v")) {
      const auto &tokens = split(rest, true);
      check_numbers("v", tokens, 3, 7);
      ++_positions;
    } else if (keyword("vn")) {
      const auto &tokens = split(rest, true);
      check_numbers("vn", tokens, 3, 3);
      ++_normals;
    } else if (keyword("vt")) {
      const auto &tokens = split(rest, true);
      check_numbers("vt", tokens, 2, 3);
      ++_uvs;
    } else if (keyword("f")) {
      // No comments: tinyobj would read '#' as a malformed corner.
      const auto &tokens = split(rest, false);
      for (size_t i = 1; i < tokens.size(); ++i)
        check_corner(tokens[i]);
      size_t corners = tokens.size() - 1;
      if (corners > std::numeric_limits<uint32_t>::max())
        error("the face has too many corners");
      // tinyobj drops faces of fewer than three corners; so do we.
      if (corners >= 3) {
        _check.face_sizes.push_back(uint32_t(corners));
        _check.corner_count += corners;
      }
    } else if (rest == "v" || rest == "vn" || rest == "vt" || rest == "f") {
      error("'" + std::string(rest) + "' without values");
    }
  }

  const std::filesystem::path &_path;
  const mesh_io::FileBytes &_file;
  size_t _line = 0;
  size_t _positions = 0, _normals = 0, _uvs = 0;
  std::vector<std::string_view> _tokens;
  ObjCheck _check;
};

/// tinyobj reads an std::istream; this one reads the bytes already in memory.
class MemoryStreamBuffer : public std::streambuf {
public:
  MemoryStreamBuffer(const char *begin, size_t size) {
    char *p = const_cast<char *>(begin); // only read: the get area
    setg(p, p, p + size);
  }
};

constexpr uint32_t no_vertex = std::numeric_limits<uint32_t>::max();

} // namespace

MeshData load_obj(const std::filesystem::path &path) {
  mesh_io::FileBytes file = mesh_io::read_file(path);
  ObjCheck check = ObjChecker(path, file).run();

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::string warnings, errors;
  {
    MemoryStreamBuffer buffer(file.begin(), file.size());
    std::istream stream(&buffer);
    // No material reader: `mtllib` is ignored. No triangulation: we fan
    // polygons ourselves, as Mitsuba does (tinyobj splits quads by their
    // shorter diagonal).
    bool ok = tinyobj::LoadObj(&attrib, &shapes, /*materials=*/nullptr, &warnings, &errors, &stream,
                               /*readMatFn=*/nullptr,
                               /*triangulate=*/false,
                               /*default_vcols_fallback=*/false);
    if (!ok) {
      while (!errors.empty() && (errors.back() == '\n' || errors.back() == '.'))
        errors.pop_back();
      fail(path, "", "tinyobjloader: " + errors);
    }
  }
  file.release(); // the text is no longer needed

  size_t tiny_corners = 0;
  for (const tinyobj::shape_t &shape : shapes)
    tiny_corners += shape.mesh.indices.size();
  if (tiny_corners != check.corner_count)
    fail(path, "",
         "tinyobjloader read " + std::to_string(tiny_corners) +
             " face corners where the file has " + std::to_string(check.corner_count));

  const size_t position_count = attrib.vertices.size() / 3;
  const size_t normal_count = attrib.normals.size() / 3;
  const size_t uv_count = attrib.texcoords.size() / 2;

  // Vertices are distinct (position, uv, normal) index triples. Each
  // position heads a chain of the vertices made from it (Mitsuba's scheme):
  // the chains are short, a position's valence at most.
  std::vector<uint32_t> chain_head(position_count, no_vertex);
  std::vector<uint32_t> chain_next;
  std::vector<int> vertex_position, vertex_uv, vertex_normal;
  auto vertex_of = [&](const tinyobj::index_t &corner) -> uint32_t {
    int p = corner.vertex_index, t = corner.texcoord_index, n = corner.normal_index;
    // The checker has proven these in range; a disagreement with tinyobj
    // must not turn into a read out of bounds.
    if (p < 0 || size_t(p) >= position_count || t < -1 || (t >= 0 && size_t(t) >= uv_count) ||
        n < -1 || (n >= 0 && size_t(n) >= normal_count))
      fail(path, "", "tinyobjloader returned an index out of range");
    for (uint32_t v = chain_head[p]; v != no_vertex; v = chain_next[v])
      if (vertex_uv[v] == t && vertex_normal[v] == n)
        return v;
    if (vertex_position.size() >= no_vertex)
      fail(path, "", "more than 2^32 - 1 vertices");
    uint32_t v = uint32_t(vertex_position.size());
    vertex_position.push_back(p);
    vertex_uv.push_back(t);
    vertex_normal.push_back(n);
    chain_next.push_back(chain_head[p]);
    chain_head[p] = v;
    return v;
  };

  MeshData mesh;
  size_t triangle_count = 0;
  for (uint32_t size : check.face_sizes)
    triangle_count += size - 2;
  mesh.triangles.reserve(triangle_count);
  size_t face = 0;
  std::vector<uint32_t> polygon;
  for (const tinyobj::shape_t &shape : shapes) {
    const std::vector<tinyobj::index_t> &corners = shape.mesh.indices;
    size_t c = 0;
    while (c < corners.size()) {
      if (face == check.face_sizes.size())
        fail(path, "", "tinyobjloader read more faces than the file has");
      uint32_t size = check.face_sizes[face++];
      if (c + size > corners.size())
        fail(path, "", "tinyobjloader split a face across groups");
      polygon.clear();
      for (uint32_t k = 0; k < size; ++k)
        polygon.push_back(vertex_of(corners[c + k]));
      for (uint32_t k = 1; k + 1 < size; ++k)
        mesh.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
      c += size;
    }
  }
  mesh_io::require_triangles(path, mesh);

  const size_t vertex_count = vertex_position.size();
  bool has_uvs = false, has_normals = false;
  for (size_t v = 0; v < vertex_count; ++v) {
    has_uvs |= vertex_uv[v] >= 0;
    has_normals |= vertex_normal[v] >= 0;
  }
  mesh.positions.resize(vertex_count);
  for (size_t v = 0; v < vertex_count; ++v) {
    const float *p = &attrib.vertices[3 * size_t(vertex_position[v])];
    mesh.positions[v] = float3{p[0], p[1], p[2]};
  }
  if (has_normals) {
    mesh.normals.resize(vertex_count, float3{0.f, 0.f, 0.f});
    for (size_t v = 0; v < vertex_count; ++v)
      if (int n = vertex_normal[v]; n >= 0) {
        const float *d = &attrib.normals[3 * size_t(n)];
        mesh.normals[v] = normalize(float3{d[0], d[1], d[2]});
      }
  }
  if (has_uvs) {
    mesh.uvs.resize(vertex_count, float2{0.f, 0.f});
    for (size_t v = 0; v < vertex_count; ++v)
      if (int t = vertex_uv[v]; t >= 0) {
        const float *d = &attrib.texcoords[2 * size_t(t)];
        mesh.uvs[v] = float2{d[0], d[1]};
      }
  }
  return mesh;
}

} // namespace luisa::render
