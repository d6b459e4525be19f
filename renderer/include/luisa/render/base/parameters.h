//===- parameters.h - plugin parameters as buffer words ---------*- C++ -*-===//
//
// Plugins of one kind (materials, textures, lights) whose instances share a
// model share kernel code; what differs between instances is data. Each
// instance writes its parameters as 32-bit words into the device scene's
// parameter buffer (ParameterEncoder, on the host), and its kernel code reads
// them back in the same order (ParameterReader, in the kernel), starting at
// the instance's offset. A parameter that is a texture is written as the
// texture's index in the texture table; a nested material (twosided, blend)
// writes its own words inline, so one offset reaches the whole tree.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/interaction.h"

#include <luisa/core/basic_types.h>

#include <bit>
#include <cstdint>
#include <optional>
#include <string_view>
#include <span>
#include <vector>

namespace luisa::render {

class Texture;
class Light;
struct ImageData;

/// A sphere enclosing the scene's shapes (Mitsuba's bbox().bounding_sphere()).
struct BoundingSphere {
  double3 center{0.0, 0.0, 0.0};
  double radius = 0.0;
};

/// What plugins need from the device scene while they encode themselves.
class EncoderContext {
public:
  virtual ~EncoderContext() = default;
  /// The index of a texture in the texture table (encoded on first use).
  [[nodiscard]] virtual uint32_t texture_index(const Texture *texture) = 0;
  /// The accel instance an area light sits on.
  [[nodiscard]] virtual uint32_t emitter_instance(const Light *light) = 0;
  /// A bindless slot holding `image` as linear float4 texels, sampled
  /// bilinearly or not, with `wrap` (0 repeat, 1 clamp, 2 mirror), with
  /// the full chain of mip levels where `mip_mapped`.
  [[nodiscard]] virtual uint32_t image_slot(const ImageData &image, bool bilinear,
                                            uint32_t wrap, bool mip_mapped) = 0;
  /// A bindless slot holding `words` as a buffer of uint (tables too large
  /// for the parameter words, e.g. an envmap's sampling distribution), read
  /// in kernels by DeviceScene::read_word.
  [[nodiscard]] virtual uint32_t buffer_slot(std::span<const uint32_t> words) = 0;
  /// For the mesh attribute `name` ("vertex_color", "face_<name>", ...): a
  /// bindless buffer (read_word) of 3 words per accel instance: the slot of
  /// the attribute's values (3 floats per vertex or triangle, a scalar
  /// repeated), 1 for a face attribute (else 0), and the slot of the mesh's
  /// triangles; ~0u first where the instance has no such attribute. Nothing
  /// where no shape of the scene has it.
  [[nodiscard]] virtual std::optional<uint32_t> mesh_attribute_table(std::string_view name) = 0;
  /// The bounding sphere of the scene's shapes (computed on first use), for
  /// what environment emitters estimate of their power.
  [[nodiscard]] virtual BoundingSphere scene_bounds() = 0;
};

class ParameterEncoder {
public:
  ParameterEncoder(std::vector<uint32_t> &words, EncoderContext &context) noexcept
      : _words{&words}, _context{&context} {}

  void write(uint32_t v) { _words->push_back(v); }
  void write(float v) { _words->push_back(std::bit_cast<uint32_t>(v)); }
  void write(float3 v) {
    write(v.x);
    write(v.y);
    write(v.z);
  }
  void write(const float4x4 &m) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        write(m[c][r]);
  }
  void write_texture(const Texture *texture) { write(_context->texture_index(texture)); }
  [[nodiscard]] EncoderContext &context() const noexcept { return *_context; }
  [[nodiscard]] size_t size() const noexcept { return _words->size(); }

private:
  std::vector<uint32_t> *_words;
  EncoderContext *_context;
};

namespace device {

/// Reads an instance's words in the order they were written; the cursor
/// advances on the host while recording, so reads are at constant offsets
/// from the instance's base.
class ParameterReader {
public:
  ParameterReader(const compute::BufferView<uint> &words, Expr<uint> base)
      : _words{words}, _base{base} {}

  [[nodiscard]] UInt read_uint() { return _words->read(_base + _cursor++); }
  [[nodiscard]] Float read_float() { return as<float>(read_uint()); }
  [[nodiscard]] Float3 read_float3() {
    Float x = read_float();
    Float y = read_float();
    Float z = read_float();
    return make_float3(x, y, z);
  }
  [[nodiscard]] Float4x4 read_float4x4() {
    Float4 c[4];
    for (Float4 &column : c) {
      Float x = read_float();
      Float y = read_float();
      Float z = read_float();
      Float w = read_float();
      column = make_float4(x, y, z, w);
    }
    return make_float4x4(c[0], c[1], c[2], c[3]);
  }
  /// A texture parameter: its index in the texture table.
  [[nodiscard]] UInt read_texture() { return read_uint(); }
  [[nodiscard]] uint32_t cursor() const noexcept { return _cursor; }

private:
  compute::BufferView<uint> _words;
  UInt _base;
  uint32_t _cursor = 0;
};

} // namespace device
} // namespace luisa::render
