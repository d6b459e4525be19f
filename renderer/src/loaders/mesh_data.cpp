//===- mesh_data.cpp - MeshData, vertex normals, the readers' helpers -----===//
//
// compute_vertex_normals() follows Mitsuba 3's Mesh::recompute_vertex_normals
// (src/render/mesh.cpp, v3.x releases), itself after Thürmer and Wüthrich,
// "Computing Vertex Normals from Polygonal Facets" (JGT 3(1), 1998):
//  - each triangle's unit normal, cross(p1 - p0, p2 - p0) normalized (so the
//    counter-clockwise winding faces outwards), is added to each of its three
//    vertices weighted by the triangle's interior angle at that vertex;
//  - triangles whose cross product is zero (degenerate: repeated or collinear
//    corners) contribute nothing, and stay in the mesh;
//  - sums are normalized; a vertex with a zero sum (unreferenced, or only in
//    degenerate triangles) gets Mitsuba's placeholder (1, 0, 0);
//  - accumulation is in single precision, triangle by triangle in file order,
//    as Mitsuba's scalar variants do.
// Vertices are the mesh's own: split copies of one position (an OBJ UV seam)
// get separate normals, as in Mitsuba 3.0-3.9.
//
//===----------------------------------------------------------------------===//

#include "mesh_io_common.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <system_error>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace luisa::render {

size_t MeshData::memory_bytes() const noexcept {
  size_t bytes = positions.size() * sizeof(float3) + normals.size() * sizeof(float3) +
                 uvs.size() * sizeof(float2) + colors.size() * sizeof(float3) +
                 triangles.size() * sizeof(compute::Triangle);
  for (const MeshAttribute &a : attributes)
    bytes += a.values.size() * sizeof(float);
  return bytes;
}

const MeshAttribute *MeshData::attribute(std::string_view name) const noexcept {
  for (const MeshAttribute &a : attributes)
    if (a.name == name)
      return &a;
  return nullptr;
}

namespace {

/// The angle between unit vectors a and b, accurate near 0 and π where
/// acos(dot) is not (Mitsuba's unit_angle).
float unit_angle(float3 a, float3 b) noexcept {
  auto safe_asin = [](float x) { return std::asin(std::clamp(x, -1.f, 1.f)); };
  if (dot(a, b) < 0.f)
    return std::numbers::pi_v<float> - 2.f * safe_asin(0.5f * length(a + b));
  return 2.f * safe_asin(0.5f * length(b - a));
}

} // namespace

void compute_vertex_normals(MeshData &mesh) {
  const size_t vertex_count = mesh.positions.size();
  std::vector<float3> sums(vertex_count, float3{0.f, 0.f, 0.f});
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const compute::Triangle &tri = mesh.triangles[t];
    const uint index[3] = {tri.i0, tri.i1, tri.i2};
    for (uint i : index)
      if (i >= vertex_count)
        throw MeshLoadError("compute_vertex_normals: triangle " + std::to_string(t) +
                            " references vertex " + std::to_string(i) + " of " +
                            std::to_string(vertex_count));
    const float3 p[3] = {mesh.positions[index[0]], mesh.positions[index[1]],
                         mesh.positions[index[2]]};
    float3 n = cross(p[1] - p[0], p[2] - p[0]);
    float length_sqr = dot(n, n);
    if (!(length_sqr > 0.f))
      continue;
    n = n * (1.f / std::sqrt(length_sqr));
    // Unit edges k -> k + 1; the angle at corner k lies between edge k and
    // the reversed edge k + 2 (negation is exact, so this is bit-identical
    // to normalizing both sides of each corner).
    float3 edge[3];
    for (int k = 0; k < 3; ++k) {
      float3 e = p[(k + 1) % 3] - p[k];
      edge[k] = e * (1.f / length(e));
    }
    for (int k = 0; k < 3; ++k) {
      float3 back = edge[(k + 2) % 3] * -1.f;
      sums[index[k]] = sums[index[k]] + n * unit_angle(edge[k], back);
    }
  }
  for (float3 &n : sums) {
    float l = length(n);
    n = l != 0.f && std::isfinite(l) ? n * (1.f / l) : float3{1.f, 0.f, 0.f};
  }
  mesh.normals = std::move(sums);
}

namespace mesh_io {

void fail(const std::filesystem::path &path, std::string_view where, std::string_view what) {
  std::string message = path.string();
  message += ": ";
  if (!where.empty()) {
    message += where;
    message += ": ";
  }
  message += what;
  throw MeshLoadError(message);
}

FileBytes &FileBytes::operator=(FileBytes &&other) noexcept {
  if (this != &other) {
    release();
    _data = std::exchange(other._data, "");
    _size = std::exchange(other._size, 0);
    _mapped = std::exchange(other._mapped, false);
    _owned = std::move(other._owned);
  }
  return *this;
}

void FileBytes::release() noexcept {
  if (_mapped)
    ::munmap(const_cast<char *>(_data), _size);
  _owned.reset();
  _data = "";
  _size = 0;
  _mapped = false;
}

FileBytes read_file(const std::filesystem::path &path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    fail(path, "", "cannot open the file: it does not exist");
  if (std::filesystem::is_directory(status))
    fail(path, "", "cannot open the file: it is a directory");
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    fail(path, "", std::string("cannot open the file: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};

  FileBytes bytes;
  struct stat info {};
  if (::fstat(fd, &info) == 0 && S_ISREG(info.st_mode) && info.st_size > 0) {
    void *mapped =
        ::mmap(nullptr, size_t(info.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (mapped != MAP_FAILED) {
      bytes._data = static_cast<const char *>(mapped);
      bytes._size = size_t(info.st_size);
      bytes._mapped = true;
      return bytes;
    }
  }
  // Not a regular file, or not mappable: read until the end.
  size_t capacity = size_t(1) << 16, size = 0;
  std::unique_ptr<char[]> buffer(new char[capacity]);
  for (;;) {
    ssize_t got = ::read(fd, buffer.get() + size, capacity - size);
    if (got < 0) {
      if (errno == EINTR)
        continue;
      fail(path, "", std::string("cannot read the file: ") + std::strerror(errno));
    }
    if (got == 0)
      break;
    size += size_t(got);
    if (size == capacity) {
      std::unique_ptr<char[]> larger(new char[capacity * 2]);
      std::memcpy(larger.get(), buffer.get(), size);
      buffer = std::move(larger);
      capacity *= 2;
    }
  }
  bytes._owned = std::move(buffer);
  bytes._data = bytes._owned.get();
  bytes._size = size;
  return bytes;
}

void require_triangles(const std::filesystem::path &path, const MeshData &mesh) {
  if (mesh.triangles.empty())
    fail(path, "", "the mesh is empty (no faces)");
}

} // namespace mesh_io
} // namespace luisa::render
