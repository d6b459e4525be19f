//===- bindless.h - bindless arrays of buffers and textures -----*- C++ -*-===//
//
// A BindlessArray is a fixed number of slots, each empty or referencing a
// buffer view or an image or volume with its sampler. Kernels index it
// at run time (luisa/dsl/bindless.h):
//
//   BindlessArray heap = device.create_bindless_array(64);
//   heap.emplace_on_update(0, vertices);                  // a buffer view
//   heap.emplace_on_update(1, albedo, Sampler::linear(), // an image with
//                          {.mip_levels = 0, .srgb = true}); // mips, sRGB
//   stream << heap.update() << shader(heap).dispatch(n);
//
// Changes are recorded on the host and take effect with the update command,
// in stream order. Kernels always see the current content of the resources
// (writes after the update included); the resources must outlive the
// array's use. How backends implement it: docs/runtime.md.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/buffer.h"
#include "luisa/runtime/error.h"
#include "luisa/runtime/image.h"
#include "luisa/runtime/resource.h"

#include <algorithm>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace luisa::compute {

class BindlessArray final : public Resource {
public:
  BindlessArray() noexcept = default;
  BindlessArray(std::shared_ptr<DeviceInterface> device, uint64_t handle, size_t size) noexcept
      : Resource{std::move(device), Tag::BINDLESS, handle}, _size{size} {}

  [[nodiscard]] size_t size() const noexcept { return _size; }

  /// Slot `slot` references the buffer view (kernels read it as elements of
  /// any type: `heap.buffer<T>(slot)`).
  template <typename T>
  void emplace_on_update(size_t slot, BufferView<T> view) {
    check(slot, view.valid(), "buffer");
    BindlessModification m;
    m.slot = slot;
    m.kind = BindlessModification::Kind::BUFFER;
    m.handle = view.handle();
    m.offset_bytes = view.offset_bytes();
    m.size_bytes = view.size_bytes();
    _pending.push_back(m);
  }
  template <typename T>
  void emplace_on_update(size_t slot, const Buffer<T> &buffer) {
    emplace_on_update(slot, buffer.view());
  }
  /// Slot `slot` references an image or volume, sampled with `sampler`,
  /// with the mip levels and colour decoding of `options`. Texels of
  /// integer images (int or uint) are sampled as floats (exact up to 2^24).
  template <typename T>
  void emplace_on_update(size_t slot, const ImageView<T> &image, Sampler sampler = {},
                         TextureOptions options = {}) {
    emplace_texture(slot, image.valid(), image.handle(), image.storage(), texel_of<T>(),
                    {image.size().x, image.size().y, 1u}, 2, sampler, options);
  }
  template <typename T>
  void emplace_on_update(size_t slot, const Image<T> &image, Sampler sampler = {},
                         TextureOptions options = {}) {
    emplace_on_update(slot, image.view(), sampler, options);
  }
  template <typename T>
  void emplace_on_update(size_t slot, const VolumeView<T> &volume, Sampler sampler = {},
                         TextureOptions options = {}) {
    emplace_texture(slot, volume.valid(), volume.handle(), volume.storage(), texel_of<T>(),
                    volume.size(), 3, sampler, options);
  }
  template <typename T>
  void emplace_on_update(size_t slot, const Volume<T> &volume, Sampler sampler = {},
                         TextureOptions options = {}) {
    emplace_on_update(slot, volume.view(), sampler, options);
  }
  /// Slot `slot` references the mip levels `levels` (level 0 first, each
  /// level max(1, size >> 1) of the one before, any storage of T), sampled
  /// with `sampler`; `srgb` as in TextureOptions, for every level.
  template <typename T>
  void emplace_on_update(size_t slot, std::span<const ImageView<T>> levels, Sampler sampler,
                         bool srgb = false) {
    check(slot, !levels.empty(), "mip level list");
    for (size_t l = 0; l < levels.size(); ++l) {
      Vector<uint, 2> want{std::max(1u, levels[0].size().x >> l), std::max(1u, levels[0].size().y >> l)};
      check(slot, levels[l].valid(), "mip level image");
      if (levels[l].size().x != want.x || levels[l].size().y != want.y)
        throw RuntimeError("bindless array: slot " + std::to_string(slot) + ": mip level " +
                           std::to_string(l) + " is " + std::to_string(levels[l].size().x) + "x" +
                           std::to_string(levels[l].size().y) + ", not " + std::to_string(want.x) +
                           "x" + std::to_string(want.y));
      if (srgb && levels[l].storage() > PixelStorage::BYTE4)
        throw RuntimeError("bindless array: slot " + std::to_string(slot) + ": mip level " +
                           std::to_string(l) + ": sRGB decoding needs an 8-bit unorm storage");
    }
    emplace_on_update(slot, levels[0], sampler, TextureOptions{uint32_t(levels.size()), srgb});
    for (size_t l = 1; l < levels.size(); ++l)
      _pending.back().levels.push_back(levels[l].handle());
  }
  template <typename T>
  void emplace_on_update(size_t slot, const std::vector<ImageView<T>> &levels, Sampler sampler,
                         bool srgb = false) {
    emplace_on_update(slot, std::span<const ImageView<T>>{levels}, sampler, srgb);
  }
  /// Empties slot `slot`.
  void remove_on_update(size_t slot) {
    check(slot, true, "slot");
    BindlessModification m;
    m.slot = slot;
    _pending.push_back(m);
  }
  /// The changes recorded since the last update, as a command.
  [[nodiscard]] std::unique_ptr<BindlessArrayUpdateCommand> update() {
    return std::make_unique<BindlessArrayUpdateCommand>(handle(), std::exchange(_pending, {}));
  }
  /// In a kernel or callable: `heap->buffer<T>(slot)` captures the array.
  /// (A template, as the proxy is defined by the DSL.)
  template <typename Self = BindlessArray>
  [[nodiscard]] detail::CaptureProxy<Self> operator->() const {
    return detail::CaptureProxy<Self>{*this};
  }

private:
  template <typename T>
  static constexpr BindlessModification::Texel texel_of() noexcept {
    static_assert(std::is_same_v<T, float> || std::is_same_v<T, int> || std::is_same_v<T, uint>,
                  "bindless textures have float, int or uint texels");
    if constexpr (std::is_same_v<T, float>)
      return BindlessModification::Texel::FLOAT;
    else if constexpr (std::is_same_v<T, int>)
      return BindlessModification::Texel::INT;
    else
      return BindlessModification::Texel::UINT;
  }
  void check(size_t slot, bool valid, const char *what) const {
    if (slot >= _size)
      throw RuntimeError("bindless array: slot " + std::to_string(slot) +
                         " is out of range (the array has " + std::to_string(_size) + " slots)");
    if (!valid)
      throw RuntimeError("bindless array: slot " + std::to_string(slot) + ": the " + what +
                         " was moved from or never created");
  }
  void emplace_texture(size_t slot, bool valid, uint64_t handle, PixelStorage storage,
                       BindlessModification::Texel texel, Vector<uint, 3> extent,
                       uint32_t dimension, Sampler sampler, TextureOptions options) {
    bool image = dimension == 2;
    check(slot, valid, image ? "image" : "volume");
    if (options.srgb && (storage > PixelStorage::BYTE4 || texel != BindlessModification::Texel::FLOAT))
      throw RuntimeError("bindless array: slot " + std::to_string(slot) +
                         ": sRGB decoding needs a float image or volume in an 8-bit unorm "
                         "storage (BYTE1, BYTE2 or BYTE4)");
    uint32_t largest = std::max({extent.x, extent.y, image ? 1u : extent.z});
    uint32_t full_chain = 1;
    while (largest >> full_chain)
      ++full_chain;
    if (options.mip_levels == 0)
      options.mip_levels = full_chain;
    if (options.mip_levels > full_chain)
      throw RuntimeError("bindless array: slot " + std::to_string(slot) + ": " +
                         std::to_string(options.mip_levels) + " mip levels, but a texture of " +
                         std::to_string(largest) + " texels has at most " +
                         std::to_string(full_chain));
    BindlessModification m;
    m.slot = slot;
    m.kind = image ? BindlessModification::Kind::IMAGE : BindlessModification::Kind::VOLUME;
    m.handle = handle;
    m.texel = texel;
    m.sampler = sampler;
    m.extent[0] = extent.x;
    m.extent[1] = extent.y;
    m.extent[2] = extent.z;
    m.options = options;
    _pending.push_back(m);
  }

  size_t _size = 0;
  std::vector<BindlessModification> _pending;
};

} // namespace luisa::compute
