//===- command_scheduler.cpp - dependency layers ---------------------------===//
//
// Per resource, two interval maps (Boost.ICL) hold for every range the
// highest layer (plus one) that read it and that wrote it; a command's layer
// is the maximum over the ranges it touches, so adding a command costs a few
// logarithmic-time map operations however long the list is.
//
//===----------------------------------------------------------------------===//

#include "luisa/runtime/rhi/command_scheduler.h"

#include <boost/icl/interval_map.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace luisa::compute {

namespace {

using LayerMap = boost::icl::interval_map<uint64_t, uint32_t,
                                          boost::icl::partial_absorber, std::less,
                                          boost::icl::inplace_max>;
using Range = boost::icl::interval<uint64_t>;

struct ResourceKey {
  ResourceAccess::Space space;
  uint64_t handle;
  bool operator==(const ResourceKey &) const noexcept = default;
};

struct ResourceKeyHash {
  size_t operator()(const ResourceKey &key) const noexcept {
    return std::hash<uint64_t>{}(key.handle * 4 + uint64_t(key.space));
  }
};

/// Layer + 1 of the latest reads and writes of each range of one resource.
struct ResourceLayers {
  LayerMap reads;
  LayerMap writes;
};

uint32_t max_over(const LayerMap &map, uint64_t begin, uint64_t end) {
  uint32_t result = 0;
  auto [first, last] = map.equal_range(Range::right_open(begin, end));
  for (auto it = first; it != last; ++it)
    result = std::max(result, it->second);
  return result;
}

void add_buffer(std::vector<ResourceAccess> &accesses, uint64_t handle,
                uint64_t offset, uint64_t size, bool write) {
  if (size != 0)
    accesses.push_back(
        {ResourceAccess::Space::BUFFER, handle, offset, offset + size, write});
}

void add_host(std::vector<ResourceAccess> &accesses, const void *data,
              uint64_t size, bool write) {
  if (size != 0 && data) {
    auto begin = reinterpret_cast<uintptr_t>(data);
    accesses.push_back({ResourceAccess::Space::HOST, 0, begin, begin + size, write});
  }
}

void add_texture(std::vector<ResourceAccess> &accesses, uint64_t handle,
                 bool write) {
  accesses.push_back({ResourceAccess::Space::TEXTURE, handle, 0,
                      std::numeric_limits<uint64_t>::max(), write});
}

void add_geometry(std::vector<ResourceAccess> &accesses, uint64_t handle,
                  bool write) {
  accesses.push_back({ResourceAccess::Space::GEOMETRY, handle, 0,
                      std::numeric_limits<uint64_t>::max(), write});
}

} // namespace

void collect_accesses(const Command &command,
                      std::vector<ResourceAccess> &accesses) {
  switch (command.tag()) {
  case Command::Tag::BUFFER_UPLOAD: {
    auto &c = static_cast<const BufferUploadCommand &>(command);
    add_buffer(accesses, c.handle(), c.offset(), c.size(), true);
    add_host(accesses, c.data(), c.size(), false);
    return;
  }
  case Command::Tag::BUFFER_DOWNLOAD: {
    auto &c = static_cast<const BufferDownloadCommand &>(command);
    add_buffer(accesses, c.handle(), c.offset(), c.size(), false);
    add_host(accesses, c.data(), c.size(), true);
    return;
  }
  case Command::Tag::BUFFER_COPY: {
    auto &c = static_cast<const BufferCopyCommand &>(command);
    add_buffer(accesses, c.src_handle(), c.src_offset(), c.size(), false);
    add_buffer(accesses, c.dst_handle(), c.dst_offset(), c.size(), true);
    return;
  }
  case Command::Tag::TEXTURE_UPLOAD: {
    auto &c = static_cast<const TextureUploadCommand &>(command);
    add_texture(accesses, c.handle(), true);
    add_host(accesses, c.data(), c.size(), false);
    return;
  }
  case Command::Tag::TEXTURE_DOWNLOAD: {
    auto &c = static_cast<const TextureDownloadCommand &>(command);
    add_texture(accesses, c.handle(), false);
    add_host(accesses, c.data(), c.size(), true);
    return;
  }
  case Command::Tag::SHADER_DISPATCH: {
    auto &c = static_cast<const ShaderDispatchCommand &>(command);
    for (const ShaderDispatchCommand::Argument &arg : c.arguments()) {
      using Tag = ShaderDispatchCommand::Argument::Tag;
      if (arg.tag == Tag::UNIFORM || arg.usage == ResourceUsage::NONE)
        continue;
      bool writes = (uint8_t(arg.usage) & uint8_t(ResourceUsage::WRITE)) != 0;
      // A read-write argument is recorded as a write: it conflicts with
      // every read and write a read would, and more.
      if (arg.tag == Tag::BUFFER)
        add_buffer(accesses, arg.handle, arg.offset, arg.size, writes);
      else if (arg.tag == Tag::ACCEL || arg.tag == Tag::BINDLESS)
        add_geometry(accesses, arg.handle, false);
      else
        add_texture(accesses, arg.handle, writes);
    }
    for (const ShaderDispatchCommand::IndirectRead &read : c.indirect_reads())
      add_buffer(accesses, read.handle, read.offset, read.size, false);
    return;
  }
  case Command::Tag::MESH_BUILD: {
    auto &c = static_cast<const MeshBuildCommand &>(command);
    add_buffer(accesses, c.vertex_buffer(), c.vertex_offset(), c.vertex_size(), false);
    add_buffer(accesses, c.triangle_buffer(), c.triangle_offset(), c.triangle_size(), false);
    add_geometry(accesses, c.mesh(), true);
    return;
  }
  case Command::Tag::BINDLESS_UPDATE: {
    // The slots themselves; the resources in them are read by the commands
    // that use the array (backends/common/bindless_heap.h).
    add_geometry(accesses, static_cast<const BindlessArrayUpdateCommand &>(command).handle(), true);
    return;
  }
  case Command::Tag::ACCEL_BUILD: {
    auto &c = static_cast<const AccelBuildCommand &>(command);
    for (const AccelInstance &instance : c.instances())
      if (instance.kind == AccelInstanceKind::MESH) // analytic shapes read no resource
        add_geometry(accesses, instance.mesh, false);
    add_geometry(accesses, c.accel(), true);
    return;
  }
  }
}

struct CommandScheduler::Impl {
  bool reorder;
  std::unordered_map<ResourceKey, ResourceLayers, ResourceKeyHash> resources;
  std::vector<uint32_t> layer_of;
  uint32_t layer_count = 0;
  std::vector<ResourceAccess> scratch;
};

CommandScheduler::CommandScheduler(bool reorder)
    : _impl{std::make_unique<Impl>()} {
  _impl->reorder = reorder;
}

CommandScheduler::~CommandScheduler() = default;
CommandScheduler::CommandScheduler(CommandScheduler &&) noexcept = default;
CommandScheduler &CommandScheduler::operator=(CommandScheduler &&) noexcept = default;

uint32_t CommandScheduler::add(const Command &command) {
  _impl->scratch.clear();
  collect_accesses(command, _impl->scratch);
  return add(_impl->scratch);
}

uint32_t CommandScheduler::add(std::span<const ResourceAccess> accesses) {
  Impl &impl = *_impl;
  uint32_t layer = 0;
  if (!impl.reorder) {
    layer = uint32_t(impl.layer_of.size());
  } else {
    // Every earlier conflicting command is in a layer below `layer`: their
    // maps hold layer + 1.
    for (const ResourceAccess &access : accesses) {
      if (access.begin >= access.end)
        continue;
      auto it = impl.resources.find({access.space, access.handle});
      if (it == impl.resources.end())
        continue;
      layer = std::max(layer, max_over(it->second.writes, access.begin, access.end));
      if (access.write)
        layer = std::max(layer, max_over(it->second.reads, access.begin, access.end));
    }
    for (const ResourceAccess &access : accesses) {
      if (access.begin >= access.end)
        continue;
      ResourceLayers &layers = impl.resources[{access.space, access.handle}];
      auto entry = std::make_pair(Range::right_open(access.begin, access.end),
                                  layer + 1);
      (access.write ? layers.writes : layers.reads) += entry;
    }
  }
  impl.layer_of.push_back(layer);
  impl.layer_count = std::max(impl.layer_count, layer + 1);
  return layer;
}

CommandSchedule CommandScheduler::finish() {
  Impl &impl = *_impl;
  CommandSchedule schedule;
  // A counting sort by layer keeps list order within a layer.
  schedule._layer_begin.assign(impl.layer_count + 1, 0);
  for (uint32_t layer : impl.layer_of)
    ++schedule._layer_begin[layer + 1];
  for (size_t l = 1; l < schedule._layer_begin.size(); ++l)
    schedule._layer_begin[l] += schedule._layer_begin[l - 1];
  schedule._order.resize(impl.layer_of.size());
  std::vector<uint32_t> next(schedule._layer_begin.begin(),
                             schedule._layer_begin.end() - 1);
  for (uint32_t i = 0; i < impl.layer_of.size(); ++i)
    schedule._order[next[impl.layer_of[i]]++] = i;
  schedule._layer_of = std::move(impl.layer_of);
  impl.layer_of = {};
  impl.layer_count = 0;
  impl.resources.clear();
  return schedule;
}

bool command_reordering_default() noexcept {
  static const bool enabled = [] {
    const char *value = std::getenv("LUISA_COMMAND_REORDER");
    return !(value && (std::strcmp(value, "off") == 0 ||
                       std::strcmp(value, "0") == 0));
  }();
  return enabled;
}

} // namespace luisa::compute
