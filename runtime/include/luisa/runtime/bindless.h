//===- bindless.h - bindless arrays of buffers and textures -----*- C++ -*-===//
//
// A BindlessArray is a fixed number of slots, each empty or referencing a
// buffer view or a float image or volume with its sampler. Kernels index it
// at run time (luisa/dsl/bindless.h):
//
//   BindlessArray heap = device.create_bindless_array(64);
//   heap.emplace_on_update(0, vertices);                  // a buffer view
//   heap.emplace_on_update(1, albedo, Sampler::linear()); // an image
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

#include <string>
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
  /// Slot `slot` references a float image or volume, sampled with `sampler`.
  void emplace_on_update(size_t slot, const ImageView<float> &image, Sampler sampler = {}) {
    emplace_texture(slot, image.valid(), image.handle(), {image.size().x, image.size().y, 1u}, 2,
                    sampler);
  }
  void emplace_on_update(size_t slot, const Image<float> &image, Sampler sampler = {}) {
    emplace_on_update(slot, image.view(), sampler);
  }
  void emplace_on_update(size_t slot, const VolumeView<float> &volume, Sampler sampler = {}) {
    emplace_texture(slot, volume.valid(), volume.handle(), volume.size(), 3, sampler);
  }
  void emplace_on_update(size_t slot, const Volume<float> &volume, Sampler sampler = {}) {
    emplace_on_update(slot, volume.view(), sampler);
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
  void check(size_t slot, bool valid, const char *what) const {
    if (slot >= _size)
      throw RuntimeError("bindless array: slot " + std::to_string(slot) +
                         " is out of range (the array has " + std::to_string(_size) + " slots)");
    if (!valid)
      throw RuntimeError("bindless array: slot " + std::to_string(slot) + ": the " + what +
                         " was moved from or never created");
  }
  void emplace_texture(size_t slot, bool valid, uint64_t handle, Vector<uint, 3> extent,
                       uint32_t dimension, Sampler sampler) {
    bool image = dimension == 2;
    check(slot, valid, image ? "image" : "volume");
    BindlessModification m;
    m.slot = slot;
    m.kind = image ? BindlessModification::Kind::IMAGE : BindlessModification::Kind::VOLUME;
    m.handle = handle;
    m.sampler = sampler;
    m.extent[0] = extent.x;
    m.extent[1] = extent.y;
    m.extent[2] = extent.z;
    _pending.push_back(m);
  }

  size_t _size = 0;
  std::vector<BindlessModification> _pending;
};

} // namespace luisa::compute
