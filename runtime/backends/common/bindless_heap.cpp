//===- bindless_heap.cpp - bindless arrays as packed heaps ----------------===//

#include "bindless_heap.h"
#include "messages.h"

#include "luisa/runtime/error.h"
#include "luisa/runtime/rhi/command_scheduler.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

namespace luisa::compute::backend {

namespace {

constexpr size_t kAlignment = 16;

size_t align_up(size_t bytes) { return (bytes + kAlignment - 1) / kAlignment * kAlignment; }

std::array<uint32_t, 3> level_extent(const BindlessModification &m, uint32_t level) {
  return {std::max(1u, m.extent[0] >> level), std::max(1u, m.extent[1] >> level),
          std::max(1u, m.extent[2] >> level)};
}

size_t texel_count(std::array<uint32_t, 3> extent) {
  return size_t(extent[0]) * extent[1] * extent[2];
}

/// Texels of every level of a texture slot.
size_t texel_count(const BindlessModification &m) {
  size_t count = 0;
  for (uint32_t level = 0; level < m.options.mip_levels; ++level)
    count += texel_count(level_extent(m, level));
  return count;
}

float srgb_to_linear(uint32_t byte) {
  double c = double(byte) / 255.0;
  return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

} // namespace

ResourceCreationInfo BindlessHeaps::create(size_t size) {
  if (size == 0 || size > (UINT32_MAX - kBindlessHeaderWords) / kBindlessSlotWords)
    throw RuntimeError("cannot create a bindless array of " + std::to_string(size) + " slots");
  uint64_t handle = _next_handle();
  std::lock_guard lock{_mutex};
  _arrays[handle].slots.resize(size);
  ++_count;
  return {handle, nullptr};
}

void BindlessHeaps::reference(const BindlessModification &m, bool add) {
  if (m.kind == BindlessModification::Kind::REMOVE)
    return;
  auto count = [&](uint64_t handle) {
    if (add) {
      ++_references[handle];
      _writes.try_emplace(handle, 0);
    } else if (auto it = _references.find(handle); it != _references.end() && --it->second == 0) {
      _references.erase(it);
      _writes.erase(handle);
    }
  };
  count(m.handle);
  for (uint64_t level : m.levels)
    count(level);
}

void BindlessHeaps::destroy(uint64_t handle) noexcept {
  std::lock_guard lock{_mutex};
  auto it = _arrays.find(handle);
  if (it == _arrays.end())
    return;
  for (const Slot &slot : it->second.slots)
    reference(slot.resource, false);
  if (it->second.heap != invalid_resource_handle)
    _device.destroy_buffer(it->second.heap);
  _arrays.erase(it);
  --_count;
}

void BindlessHeaps::apply(Array &array, const BindlessArrayUpdateCommand &command) {
  for (const BindlessModification &m : command.modifications()) {
    if (m.slot >= array.slots.size())
      throw RuntimeError("bindless array update: slot " + std::to_string(m.slot) +
                         " is out of range (the array has " + std::to_string(array.slots.size()) +
                         " slots)");
    reference(array.slots[m.slot].resource, false);
    array.slots[m.slot] = Slot{m};
    reference(m, true);
  }
  // The layout: slot records, then every resource at a 16-byte boundary.
  size_t bytes = 4 * (kBindlessHeaderWords + kBindlessSlotWords * array.slots.size() +
                      kBindlessSrgbTableWords);
  for (Slot &slot : array.slots) {
    using Kind = BindlessModification::Kind;
    if (slot.resource.kind == Kind::REMOVE)
      continue;
    slot.heap_offset = bytes = align_up(bytes);
    slot.heap_size = by_address(slot.resource)            ? 0
                     : slot.resource.kind == Kind::BUFFER ? slot.resource.size_bytes
                                                          : 16 * texel_count(slot.resource);
    slot.copied = 0;
    bytes += slot.heap_size;
  }
  bytes = std::max(align_up(bytes), kAlignment);
  if (bytes > UINT32_MAX)
    throw RuntimeError("bindless array update: the heap would hold " + std::to_string(bytes) +
                       " bytes, more than 32-bit offsets reach");
  if (bytes > array.heap_bytes) {
    // Commands already accepted keep the old heap alive until they ran.
    if (array.heap != invalid_resource_handle)
      _device.destroy_buffer(array.heap);
    array.heap = _device.create_buffer(4, bytes / 4).handle;
    array.heap_bytes = bytes;
    for (Slot &slot : array.slots)
      slot.copied = 0;
  }
  array.table_dirty = true;
}

BindlessHeaps::Kernel &BindlessHeaps::kernel(Kernel &k, const ShaderModule &module) {
  if (k.shader == invalid_resource_handle) {
    ShaderOption option;
    option.bounds_checks = false;
    k.shader = _device.create_shader(module, option).handle;
    k.usage = _device.shader_argument_usage(k.shader);
  }
  return k;
}

void BindlessHeaps::prepare_use(Array &array, CommandList &out) {
  if (array.heap == invalid_resource_handle) {
    // Never updated: a heap of empty slots.
    BindlessArrayUpdateCommand nothing{0, {}};
    apply(array, nothing);
  }
  if (array.table_dirty) {
    size_t srgb_table = kBindlessHeaderWords + kBindlessSlotWords * array.slots.size();
    auto table = std::make_shared<std::vector<uint32_t>>(srgb_table + kBindlessSrgbTableWords);
    (*table)[0] = uint32_t(array.slots.size());
    (*table)[1] = uint32_t(srgb_table);
    uint64_t heap_address = _address_of ? _address_of(array.heap) : 0;
    (*table)[2] = uint32_t(heap_address);
    (*table)[3] = uint32_t(heap_address >> 32);
    for (uint32_t byte = 0; byte < kBindlessSrgbTableWords; ++byte)
      (*table)[srgb_table + byte] = std::bit_cast<uint32_t>(srgb_to_linear(byte));
    for (size_t s = 0; s < array.slots.size(); ++s) {
      const Slot &slot = array.slots[s];
      uint32_t *record = table->data() + kBindlessHeaderWords + kBindlessSlotWords * s;
      using Kind = BindlessModification::Kind;
      switch (slot.resource.kind) {
      case Kind::REMOVE:
        break;
      case Kind::BUFFER:
        record[0] = 1;
        record[1] = uint32_t(slot.heap_offset);
        record[2] = uint32_t(slot.resource.size_bytes);
        if (by_address(slot.resource)) {
          uint64_t address = _address_of(slot.resource.handle) + slot.resource.offset_bytes;
          record[0] = 4;
          record[1] = uint32_t(address);
          record[3] = uint32_t(address >> 32);
        }
        break;
      case Kind::IMAGE:
      case Kind::VOLUME:
        record[0] = slot.resource.kind == Kind::IMAGE ? 2 : 3;
        record[1] = uint32_t(slot.heap_offset / 4);
        std::copy(std::begin(slot.resource.extent), std::end(slot.resource.extent), record + 2);
        record[5] = uint32_t(slot.resource.sampler.filter) |
                    uint32_t(slot.resource.sampler.address) << 1;
        record[6] = slot.resource.options.mip_levels;
        record[7] = slot.resource.options.srgb ? 1u : 0u;
        break;
      }
    }
    out << std::make_unique<BufferUploadCommand>(array.heap, 0, table->size() * 4, table->data());
    // The table lives until the list has run.
    out.add_callback([table] {});
    array.table_dirty = false;
  }
  for (Slot &slot : array.slots) {
    using Kind = BindlessModification::Kind;
    const BindlessModification &r = slot.resource;
    if (r.kind == Kind::REMOVE || by_address(r))
      continue;
    // The writes to every texture the slot copies (its levels too).
    uint64_t version = _writes.at(r.handle) + 1;
    for (uint64_t level : r.levels)
      version += _writes.at(level);
    if (slot.copied == version)
      continue;
    if (r.kind == Kind::BUFFER) {
      if (r.size_bytes != 0)
        out << std::make_unique<BufferCopyCommand>(r.handle, array.heap, r.offset_bytes,
                                                   slot.heap_offset, r.size_bytes);
    } else {
      uint32_t dimension = r.kind == Kind::IMAGE ? 2 : 3;
      uint32_t texel = uint32_t(r.texel);
      const Kernel &pack_kernel =
          kernel(_pack[dimension - 2][texel], bindless_pack_module(dimension, texel));
      auto pack_level = [&](uint64_t texture, size_t word_offset, std::array<uint32_t, 3> extent) {
        auto pack = std::make_unique<ShaderDispatchCommand>(pack_kernel.shader, "luisa_bindless_pack");
        pack->encode_texture(texture);
        pack->encode_buffer(array.heap, 0, array.heap_bytes, 4);
        uint32_t uniforms[3] = {uint32_t(word_offset), r.options.srgb ? 1u : 0u,
                                uint32_t(kBindlessHeaderWords + kBindlessSlotWords * array.slots.size())};
        for (uint32_t value : uniforms)
          pack->encode_uniform(&value, sizeof(value), alignof(uint32_t));
        for (size_t i = 0; i < pack_kernel.usage.size(); ++i)
          pack->set_usage(i, pack_kernel.usage[i]);
        pack->set_dispatch_size(extent);
        out << std::move(pack);
      };
      pack_level(r.handle, slot.heap_offset / 4, level_extent(r, 0));
      // Each further level: the application's texture, or made from the
      // level before, in order (they conflict on the heap, so the scheduler
      // keeps them in sequence).
      size_t from_offset = slot.heap_offset / 4;
      for (uint32_t level = 1; level < r.options.mip_levels; ++level) {
        std::array<uint32_t, 3> from = level_extent(r, level - 1), to = level_extent(r, level);
        size_t to_offset = from_offset + 4 * texel_count(from);
        if (level - 1 < r.levels.size()) {
          pack_level(r.levels[level - 1], to_offset, to);
        } else {
          const Kernel &downsample = kernel(_downsample, bindless_downsample_module());
          auto mip = std::make_unique<ShaderDispatchCommand>(downsample.shader, "luisa_bindless_mip");
          mip->encode_buffer(array.heap, 0, array.heap_bytes, 4);
          uint32_t values[6] = {uint32_t(from_offset), uint32_t(to_offset), from[0], from[1],
                                from[2], dimension == 3 ? 1u : 0u};
          for (uint32_t value : values)
            mip->encode_uniform(&value, sizeof(value), alignof(uint32_t));
          for (size_t i = 0; i < downsample.usage.size(); ++i)
            mip->set_usage(i, downsample.usage[i]);
          mip->set_dispatch_size(to);
          out << std::move(mip);
        }
        from_offset = to_offset;
      }
    }
    slot.copied = version;
  }
}

void BindlessHeaps::rewrite(CommandList &list) {
  std::lock_guard lock{_mutex};
  CommandList out;
  std::vector<ResourceAccess> accesses;
  for (auto &command : list.commands()) {
    if (command->tag() == Command::Tag::BINDLESS_UPDATE) {
      auto &update = static_cast<const BindlessArrayUpdateCommand &>(*command);
      auto it = _arrays.find(update.handle());
      if (it == _arrays.end())
        throw RuntimeError("bindless array update: the array was destroyed or never created");
      apply(it->second, update);
      continue;
    }
    if (command->tag() == Command::Tag::SHADER_DISPATCH) {
      auto &dispatch = static_cast<ShaderDispatchCommand &>(*command);
      for (size_t i = 0; i < dispatch.arguments().size(); ++i) {
        const auto &arg = dispatch.arguments()[i];
        if (arg.tag != ShaderDispatchCommand::Argument::Tag::BINDLESS)
          continue;
        auto it = _arrays.find(arg.handle);
        if (it == _arrays.end())
          throw RuntimeError("kernel @" + dispatch.kernel_name() + ": argument #" +
                             std::to_string(i) + " is a bindless array that was destroyed");
        // Kernels would read freed memory in place, copies would name
        // the heap's internal commands: a destroyed resource is this
        // dispatch's error, before anything is added for it.
        for (size_t s = 0; s < it->second.slots.size(); ++s) {
          const BindlessModification &r = it->second.slots[s].resource;
          if (r.kind == BindlessModification::Kind::REMOVE)
            continue;
          bool alive = _alive(r.handle);
          for (uint64_t level : r.levels)
            alive = alive && _alive(level);
          if (!alive)
            throw RuntimeError(
                "kernel @" + dispatch.kernel_name() + ": argument #" + std::to_string(i) +
                " is a bindless array whose slot " + std::to_string(s) + " holds " +
                (r.kind == BindlessModification::Kind::BUFFER ? "a buffer" : "a texture") +
                " that was destroyed");
        }
        prepare_use(it->second, out);
        dispatch.bind_storage(i, it->second.heap, it->second.heap_bytes, 4);
        for (const Slot &slot : it->second.slots)
          if (by_address(slot.resource))
            dispatch.add_indirect_read(slot.resource.handle, slot.resource.offset_bytes,
                                       slot.resource.size_bytes);
      }
    }
    accesses.clear();
    collect_accesses(*command, accesses);
    for (const ResourceAccess &access : accesses)
      if (access.write && (access.space == ResourceAccess::Space::BUFFER ||
                           access.space == ResourceAccess::Space::TEXTURE))
        if (auto it = _writes.find(access.handle); it != _writes.end())
          ++it->second;
    out << std::move(command);
  }
  for (auto &callback : list.callbacks())
    out.add_callback(std::move(callback));
  list = std::move(out);
}

} // namespace luisa::compute::backend
