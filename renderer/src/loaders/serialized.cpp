//===- serialized.cpp - Mitsuba's .serialized meshes (versions 3 and 4) ---===//
//
// The format, as Mitsuba 3 reads it (src/shapes/serialized.cpp; the file's
// own documentation there). Little endian throughout. Per shape:
//   uint16 0x041C, uint16 version (3 or 4), then one zlib stream holding
//   uint32 flags: 0x0001 vertex normals, 0x0002 texture coordinates,
//                 0x0008 vertex colours, 0x0010 face normals (a hint),
//                 0x1000 single / 0x2000 double precision;
//   (version 4) the shape's name, UTF-8, NUL-terminated;
//   uint64 vertex count V, uint64 triangle count F;
//   V × 3 positions, [V × 3 normals], [V × 2 uvs], [V × 3 colours], each a
//   float or (0x2000) a double; F × 3 uint32 vertex indices.
// Shapes are concatenated; the file ends with the dictionary of where each
// shape starts: uint64 offsets (version 4) or uint32 offsets (version 3),
// one per shape, then a uint32 shape count.
//
// Matched to Mitsuba: shape 0 is read from the start of the file without
// consulting the dictionary, any other through it, with the first header's
// version deciding the width of the offsets; normals are normalized (a zero
// one stays zero); UVs are stored as they are (no flip); a tangent flag
// (0x0004) carries no data. Mitsuba 3 skips the colours and ignores the
// face-normals flag of version 3 and 4 files; we return both (`colors`,
// `face_normals_hint`) and the shape plugin decides. Version 5 (the packed
// layout of Mitsuba's unreleased mesh rewrite) is refused with a message.
// Beyond Mitsuba, every count, offset and index is checked against the file
// before it is used, and each stream is inflated to its end so that zlib
// verifies its checksum: a damaged file is an error, never a crash, a huge
// allocation or silently wrong geometry.
//
//===----------------------------------------------------------------------===//

#include "mesh_io_common.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <sys/types.h>
#include <vector>

namespace luisa::render {

namespace {

using mesh_io::fail;

constexpr uint16_t serialized_magic = 0x041C;
constexpr uint16_t version_3 = 3, version_4 = 4;

enum SerializedFlags : uint32_t {
  has_normals = 0x0001,
  has_texcoords = 0x0002,
  has_colors = 0x0008,
  face_normals = 0x0010,
  double_precision = 0x2000,
};

/// The little-endian value in bytes `p`.
template <typename T> T from_little_endian(const unsigned char *p) noexcept {
  T value;
  std::memcpy(&value, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    std::reverse(bytes, bytes + sizeof(T));
    std::memcpy(&value, bytes, sizeof(T));
  }
  return value;
}

/// The file, read at given offsets.
class SerializedFile {
public:
  explicit SerializedFile(const std::filesystem::path &path)
      : _path(path), _file(nullptr, &std::fclose) {
    std::error_code ec;
    auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status))
      fail(path, "", "cannot open the file: it does not exist");
    if (std::filesystem::is_directory(status))
      fail(path, "", "cannot open the file: it is a directory");
    _file.reset(std::fopen(path.c_str(), "rb"));
    if (!_file)
      fail(path, "", std::string("cannot open the file: ") + std::strerror(errno));
    if (fseeko(_file.get(), 0, SEEK_END) != 0)
      fail(path, "", std::string("cannot seek in the file: ") + std::strerror(errno));
    off_t size = ftello(_file.get());
    if (size < 0)
      fail(path, "", std::string("cannot seek in the file: ") + std::strerror(errno));
    _size = uint64_t(size);
    _version = header_at(0, "the file");
  }

  [[nodiscard]] const std::filesystem::path &path() const noexcept { return _path; }
  [[nodiscard]] uint64_t size() const noexcept { return _size; }
  [[nodiscard]] uint16_t version() const noexcept { return _version; }
  [[nodiscard]] std::FILE *handle() const noexcept { return _file.get(); }

  /// `n` bytes at `offset`, which must lie in the file.
  void read_at(uint64_t offset, void *dst, size_t n, const std::string &what) const {
    if (offset > _size || n > _size - offset)
      fail(_path, "byte offset " + std::to_string(offset),
           "the file (" + std::to_string(_size) + " bytes) ends inside " + what);
    if (fseeko(_file.get(), off_t(offset), SEEK_SET) != 0 ||
        std::fread(dst, 1, n, _file.get()) != n)
      fail(_path, "byte offset " + std::to_string(offset),
           "cannot read " + what + ": " + std::strerror(errno));
  }

  /// Checks the 4-byte header at `offset` and returns its version.
  uint16_t header_at(uint64_t offset, const std::string &what) const {
    unsigned char bytes[4];
    read_at(offset, bytes, 4, "the header of " + what);
    uint16_t magic = from_little_endian<uint16_t>(bytes);
    uint16_t version = from_little_endian<uint16_t>(bytes + 2);
    std::string where = "byte offset " + std::to_string(offset);
    if (magic != serialized_magic)
      fail(_path, where, what + " does not start with the .serialized identifier 0x041C");
    if (version == 5)
      fail(_path, where,
           "file format version 5 (Mitsuba's packed layout) is not supported; "
           "versions 3 and 4 are");
    if (version != version_3 && version != version_4)
      fail(_path, where,
           "unknown file format version " + std::to_string(version) +
               " (versions 3 and 4 are supported)");
    return version;
  }

  /// The end-of-file dictionary's shape count, checked against the file.
  [[nodiscard]] uint32_t shape_count() const {
    unsigned char bytes[4];
    if (_size < 8)
      fail(_path, "", "the file is too short to hold a shape and its dictionary");
    read_at(_size - 4, bytes, 4, "the shape count");
    uint32_t count = from_little_endian<uint32_t>(bytes);
    uint64_t entry = _version == version_4 ? 8 : 4;
    if (count == 0 || count > (_size - 8) / entry)
      fail(_path, "byte offset " + std::to_string(_size - 4),
           "the end-of-file dictionary is malformed (it claims " + std::to_string(count) +
               " shapes)");
    return count;
  }

  /// Where shape `index` starts, from the dictionary; `index` > 0.
  [[nodiscard]] uint64_t shape_offset(uint32_t index) const {
    uint32_t count = shape_count();
    if (index >= count)
      fail(_path, "",
           "shape index " + std::to_string(index) + " is past the file's " + std::to_string(count) +
               " shape" + (count == 1 ? "" : "s"));
    uint64_t entry = _version == version_4 ? 8 : 4;
    uint64_t dictionary = _size - 4 - entry * count;
    uint64_t at = dictionary + entry * index;
    unsigned char bytes[8];
    read_at(at, bytes, size_t(entry), "the dictionary");
    uint64_t offset =
        entry == 8 ? from_little_endian<uint64_t>(bytes) : from_little_endian<uint32_t>(bytes);
    if (offset >= dictionary || dictionary - offset < 4)
      fail(_path, "byte offset " + std::to_string(at),
           "the dictionary places shape " + std::to_string(index) + " at byte " +
               std::to_string(offset) + ", outside the shape data (which ends at byte " +
               std::to_string(dictionary) + ")");
    return offset;
  }

private:
  const std::filesystem::path &_path;
  std::unique_ptr<std::FILE, int (*)(std::FILE *)> _file;
  uint64_t _size = 0;
  uint16_t _version = 0;
};

/// One shape's zlib stream, inflated straight into the caller's arrays.
class ZReader {
public:
  ZReader(const SerializedFile &file, uint64_t start, std::string where)
      : _file(file), _next(start), _where(std::move(where)) {
    if (fseeko(_file.handle(), off_t(start), SEEK_SET) != 0)
      fail(_file.path(), _where, std::string("cannot seek in the file: ") + std::strerror(errno));
    std::memset(&_z, 0, sizeof(_z));
    if (inflateInit(&_z) != Z_OK) // last: a throw from here on would leak it
      fail(_file.path(), _where, "cannot initialize zlib");
  }
  ~ZReader() { inflateEnd(&_z); }
  ZReader(const ZReader &) = delete;
  ZReader &operator=(const ZReader &) = delete;

  [[nodiscard]] const std::string &where() const noexcept { return _where; }
  /// Bytes of the uncompressed stream read so far.
  [[nodiscard]] uint64_t position() const noexcept { return _produced; }

  void read(void *dst, size_t n, const char *what) {
    auto *out = static_cast<unsigned char *>(dst);
    while (n > 0) {
      size_t step = std::min<size_t>(n, size_t(1) << 30);
      _z.next_out = out;
      _z.avail_out = uInt(step);
      while (_z.avail_out > 0) {
        if (_z.avail_in == 0) {
          size_t got = std::fread(_in, 1, sizeof(_in), _file.handle());
          if (got == 0) {
            if (std::ferror(_file.handle()))
              fail(_file.path(), _where,
                   std::string("cannot read the file: ") + std::strerror(errno));
            fail(_file.path(), _where,
                 std::string("the file ends inside the compressed ") + what +
                     " (uncompressed byte " + std::to_string(_produced + step - _z.avail_out) +
                     ")");
          }
          _z.next_in = _in;
          _z.avail_in = uInt(got);
          _next += got;
        }
        int status = inflate(&_z, Z_NO_FLUSH);
        if (status == Z_STREAM_END && _z.avail_out > 0)
          fail(_file.path(), _where,
               std::string("the compressed data ends inside the ") + what + " (uncompressed byte " +
                   std::to_string(_produced + step - _z.avail_out) + ")");
        if (status != Z_OK && status != Z_STREAM_END && status != Z_BUF_ERROR)
          fail(_file.path(), _where,
               std::string("the zlib stream is corrupt (") + (_z.msg ? _z.msg : zError(status)) +
                   ") near byte offset " + std::to_string(_next - _z.avail_in) + ", in the " +
                   what);
      }
      _produced += step;
      out += step;
      n -= step;
    }
  }

  /// Inflates to the stream's end, so that zlib checks its checksum: a
  /// damaged stream can inflate to wrong values without a format error.
  /// Whatever follows the triangles (no Mitsuba writer puts anything there)
  /// is discarded.
  void finish() {
    unsigned char scratch[4096];
    for (;;) {
      _z.next_out = scratch;
      _z.avail_out = sizeof(scratch);
      if (_z.avail_in == 0) {
        size_t got = std::fread(_in, 1, sizeof(_in), _file.handle());
        if (got == 0)
          fail(_file.path(), _where, "the file ends before the compressed stream does");
        _z.next_in = _in;
        _z.avail_in = uInt(got);
        _next += got;
      }
      int status = inflate(&_z, Z_NO_FLUSH);
      if (status == Z_STREAM_END)
        return;
      if (status != Z_OK && status != Z_BUF_ERROR)
        fail(_file.path(), _where,
             std::string("the zlib stream is corrupt (") + (_z.msg ? _z.msg : zError(status)) +
                 ") near byte offset " + std::to_string(_next - _z.avail_in));
    }
  }

  template <typename T> T read_value(const char *what) {
    unsigned char bytes[sizeof(T)];
    read(bytes, sizeof(T), what);
    return from_little_endian<T>(bytes);
  }

private:
  const SerializedFile &_file;
  uint64_t _next; // the file offset of the next byte to fetch
  std::string _where;
  z_stream _z;
  unsigned char _in[1 << 16];
  uint64_t _produced = 0;
};

/// V records of `dim` floats or doubles, into float vectors (float3/float2).
template <typename Vec>
void read_vectors(ZReader &z, std::vector<Vec> &out, size_t count, size_t dim, bool doubles,
                  const char *what) {
  constexpr size_t batch = 1 << 16;
  out.resize(count);
  const size_t scalar = doubles ? 8 : 4;
  std::vector<unsigned char> staging(std::min(count, batch) * dim * scalar);
  for (size_t first = 0; first < count; first += batch) {
    size_t n = std::min(batch, count - first);
    z.read(staging.data(), n * dim * scalar, what);
    const unsigned char *p = staging.data();
    for (size_t i = 0; i < n; ++i)
      for (size_t c = 0; c < dim; ++c, p += scalar)
        out[first + i][c] =
            doubles ? float(from_little_endian<double>(p)) : from_little_endian<float>(p);
  }
}

MeshData load_shape(const SerializedFile &file, uint32_t shape_index) {
  const std::filesystem::path &path = file.path();
  uint64_t offset = shape_index == 0 ? 0 : file.shape_offset(shape_index);
  std::string where =
      "shape " + std::to_string(shape_index) + " at byte offset " + std::to_string(offset);
  uint16_t version = file.header_at(offset, "shape " + std::to_string(shape_index));

  MeshData mesh;
  ZReader z(file, offset + 4, where);
  uint32_t flags = z.read_value<uint32_t>("flags");
  if (version == version_4) {
    constexpr size_t max_name = size_t(1) << 20;
    for (;;) {
      char c = z.read_value<char>("shape name");
      if (c == '\0')
        break;
      if (mesh.name.size() == max_name)
        fail(path, where, "the shape name is not terminated within 1 MiB");
      mesh.name.push_back(c);
    }
  }
  uint64_t vertex_count = z.read_value<uint64_t>("vertex count");
  uint64_t triangle_count = z.read_value<uint64_t>("triangle count");
  mesh.face_normals_hint = (flags & face_normals) != 0;

  const bool doubles = (flags & double_precision) != 0;
  const bool normals = (flags & has_normals) != 0, uvs = (flags & has_texcoords) != 0,
             colors = (flags & has_colors) != 0;
  if (triangle_count == 0)
    fail(path, where, "the mesh is empty (no triangles)");
  if (vertex_count > std::numeric_limits<uint32_t>::max())
    fail(path, where, "more than 2^32 - 1 vertices (" + std::to_string(vertex_count) + ")");
  if (triangle_count > (uint64_t(1) << 40))
    fail(path, where, "implausibly many triangles (" + std::to_string(triangle_count) + ")");
  // zlib inflates at most 1032 bytes from one: a count that needs more than
  // that from the rest of the file is damage, not a reason to allocate.
  uint64_t floats_per_vertex = 3 + (normals ? 3 : 0) + (uvs ? 2 : 0) + (colors ? 3 : 0);
  uint64_t needed = vertex_count * floats_per_vertex * (doubles ? 8 : 4) + triangle_count * 12;
  uint64_t available = file.size() - (offset + 4);
  if (needed / 1032 > available + 1024)
    fail(path, where,
         "the counts (" + std::to_string(vertex_count) + " vertices, " +
             std::to_string(triangle_count) + " triangles) need more data than the file holds");

  const size_t v = size_t(vertex_count);
  read_vectors(z, mesh.positions, v, 3, doubles, "vertex positions");
  if (normals)
    read_vectors(z, mesh.normals, v, 3, doubles, "vertex normals");
  if (uvs)
    read_vectors(z, mesh.uvs, v, 2, doubles, "texture coordinates");
  if (colors)
    read_vectors(z, mesh.colors, v, 3, doubles, "vertex colors");
  static_assert(sizeof(compute::Triangle) == 12);
  mesh.triangles.resize(size_t(triangle_count));
  z.read(mesh.triangles.data(), mesh.triangles.size() * 12, "triangle indices");
  z.finish();
  if constexpr (std::endian::native == std::endian::big)
    for (compute::Triangle &t : mesh.triangles)
      for (uint *i : {&t.i0, &t.i1, &t.i2})
        *i = from_little_endian<uint32_t>(reinterpret_cast<const unsigned char *>(i));

  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const compute::Triangle &tri = mesh.triangles[t];
    for (uint i : {tri.i0, tri.i1, tri.i2})
      if (i >= v)
        fail(path, where + ", triangle " + std::to_string(t),
             "vertex index " + std::to_string(i) + " is out of range (the shape has " +
                 std::to_string(v) + " vertices)");
  }
  for (size_t i = 0; i < v; ++i)
    if (!mesh_io::is_finite(mesh.positions[i]))
      fail(path, where + ", vertex " + std::to_string(i), "the position is not finite");
  for (size_t i = 0; i < mesh.normals.size(); ++i) {
    if (!mesh_io::is_finite(mesh.normals[i]))
      fail(path, where + ", vertex " + std::to_string(i), "the normal is not finite");
    mesh.normals[i] = normalize(mesh.normals[i]);
  }
  return mesh;
}

} // namespace

MeshData load_serialized(const std::filesystem::path &path, uint32_t shape_index) {
  try {
    SerializedFile file(path);
    return load_shape(file, shape_index);
  } catch (const std::bad_alloc &) {
    fail(path, "", "out of memory");
  }
}

uint32_t serialized_shape_count(const std::filesystem::path &path) {
  SerializedFile file(path);
  return file.shape_count();
}

} // namespace luisa::render
