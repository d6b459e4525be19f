//===- bindless_heap.cpp - bindless arrays as packed heaps ----------------===//

#include "bindless_heap.h"
#include "messages.h"

#include "luisa/runtime/error.h"
#include "luisa/runtime/rhi/command_scheduler.h"

#include <algorithm>
#include <cstring>

namespace luisa::compute::backend {

ShaderModule bindless_pack_module(uint32_t dimension);

namespace {

constexpr size_t kAlignment = 16;

size_t align_up(size_t bytes) { return (bytes + kAlignment - 1) / kAlignment * kAlignment; }

size_t texel_count(const BindlessModification &m) {
  return size_t(m.extent[0]) * m.extent[1] * m.extent[2];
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

void BindlessHeaps::destroy(uint64_t handle) noexcept {
  std::lock_guard lock{_mutex};
  auto it = _arrays.find(handle);
  if (it == _arrays.end())
    return;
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
    array.slots[m.slot] = Slot{m};
  }
  // The layout: slot records, then every resource at a 16-byte boundary.
  size_t bytes = 4 * (kBindlessHeaderWords + kBindlessSlotWords * array.slots.size());
  for (Slot &slot : array.slots) {
    using Kind = BindlessModification::Kind;
    if (slot.resource.kind == Kind::REMOVE)
      continue;
    slot.heap_offset = bytes = align_up(bytes);
    slot.heap_size = slot.resource.kind == Kind::BUFFER ? slot.resource.size_bytes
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

uint64_t BindlessHeaps::pack_shader(uint32_t dimension) {
  uint64_t &shader = _pack[dimension - 2];
  if (shader == invalid_resource_handle) {
    ShaderOption option;
    option.bounds_checks = false;
    shader = _device.create_shader(bindless_pack_module(dimension), option).handle;
    _pack_usage[dimension - 2] = _device.shader_argument_usage(shader);
  }
  return shader;
}

void BindlessHeaps::prepare_use(Array &array, CommandList &out) {
  if (array.heap == invalid_resource_handle) {
    // Never updated: a heap of empty slots.
    BindlessArrayUpdateCommand nothing{0, {}};
    apply(array, nothing);
  }
  if (array.table_dirty) {
    auto table = std::make_shared<std::vector<uint32_t>>(kBindlessHeaderWords +
                                                         kBindlessSlotWords * array.slots.size());
    (*table)[0] = uint32_t(array.slots.size());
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
        break;
      case Kind::IMAGE:
      case Kind::VOLUME:
        record[0] = slot.resource.kind == Kind::IMAGE ? 2 : 3;
        record[1] = uint32_t(slot.heap_offset / 4);
        std::copy(std::begin(slot.resource.extent), std::end(slot.resource.extent), record + 2);
        record[5] = uint32_t(slot.resource.sampler.filter) |
                    uint32_t(slot.resource.sampler.address) << 1;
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
    if (r.kind == Kind::REMOVE)
      continue;
    uint64_t version = _writes[r.handle] + 1;
    if (slot.copied == version)
      continue;
    if (r.kind == Kind::BUFFER) {
      if (r.size_bytes != 0)
        out << std::make_unique<BufferCopyCommand>(r.handle, array.heap, r.offset_bytes,
                                                   slot.heap_offset, r.size_bytes);
    } else {
      uint32_t dimension = r.kind == Kind::IMAGE ? 2 : 3;
      uint64_t shader = pack_shader(dimension);
      auto pack = std::make_unique<ShaderDispatchCommand>(shader, "luisa_bindless_pack");
      pack->encode_texture(r.handle);
      pack->encode_buffer(array.heap, 0, array.heap_bytes, 4);
      auto word_offset = uint32_t(slot.heap_offset / 4);
      pack->encode_uniform(&word_offset, sizeof(word_offset), alignof(uint32_t));
      const std::vector<ResourceUsage> &usage = _pack_usage[dimension - 2];
      for (size_t i = 0; i < usage.size(); ++i)
        pack->set_usage(i, usage[i]);
      pack->set_dispatch_size({r.extent[0], r.extent[1], r.extent[2]});
      out << std::move(pack);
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
        prepare_use(it->second, out);
        dispatch.bind_storage(i, it->second.heap, it->second.heap_bytes, 4);
      }
    }
    accesses.clear();
    collect_accesses(*command, accesses);
    for (const ResourceAccess &access : accesses)
      if (access.write && (access.space == ResourceAccess::Space::BUFFER ||
                           access.space == ResourceAccess::Space::TEXTURE))
        ++_writes[access.handle];
    out << std::move(command);
  }
  for (auto &callback : list.callbacks())
    out.add_callback(std::move(callback));
  list = std::move(out);
}

} // namespace luisa::compute::backend
