//===- mesh_io_common.h - what the mesh readers share -----------*- C++ -*-===//
//
// Private to LuisaRenderMeshIO: reading a whole file, the one error format
// ("<file>: <where>: <what>"), and the small numeric helpers the readers
// share (vector geometry is core/math.h's).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/loaders/mesh_loaders.h"

#include <luisa/core/math.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

namespace luisa::render::mesh_io {

/// Throws MeshLoadError "<path>: <where>: <what>" (no "<where>: " if empty).
[[noreturn]] void fail(const std::filesystem::path &path, std::string_view where,
                       std::string_view what);

/// A file's bytes: mapped where the file is a regular one (no copy, and no
/// fresh pages to fault in: for a large binary PLY that is most of the
/// time), else read into memory. Move-only.
class FileBytes {
public:
  FileBytes() = default;
  FileBytes(FileBytes &&other) noexcept { *this = std::move(other); }
  FileBytes &operator=(FileBytes &&other) noexcept;
  ~FileBytes() { release(); }

  [[nodiscard]] const char *begin() const noexcept { return _data; }
  [[nodiscard]] const char *end() const noexcept { return _data + _size; }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  /// Gives the memory back early.
  void release() noexcept;

private:
  friend FileBytes read_file(const std::filesystem::path &path);
  const char *_data = "";
  size_t _size = 0;
  bool _mapped = false;
  std::unique_ptr<char[]> _owned;
};

/// The whole file; a missing or unreadable file, or a directory, fails.
[[nodiscard]] FileBytes read_file(const std::filesystem::path &path);

[[nodiscard]] inline bool is_finite(float3 a) noexcept {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

/// sRGB transfer function inverse (IEC 61966-2-1), as Mitsuba applies it to
/// integer PLY colours.
[[nodiscard]] inline float srgb_to_linear(float x) noexcept {
  return x <= 0.04045f ? x * (1.f / 12.92f) : std::pow((x + 0.055f) * (1.f / 1.055f), 2.4f);
}

/// The "no faces" check every reader ends with.
void require_triangles(const std::filesystem::path &path, const MeshData &mesh);

} // namespace luisa::render::mesh_io
