//===- command_scheduler.h - dependency layers of a command list -*- C++ -*-===//
//
// The automatic command scheduling of the LuisaRender paper (§5.3): every
// command of a committed list has read and write sets, from the IR's usage
// analysis for kernel dispatches (ShaderDispatchCommand::Argument::usage)
// and from the byte ranges of copies. A command goes into the layer after the
// last earlier command it conflicts with (a write against a read or a write
// of an overlapping range of the same resource); commands of one layer are
// independent, so a backend runs them concurrently and synchronizes only
// between layers. Disjoint ranges of one buffer never conflict; conflicting
// commands keep their order. Host memory is a resource too: a download and a
// later upload from the same host bytes are ordered.
//
//   CommandScheduler scheduler;
//   for (auto &command : list.commands())
//     scheduler.add(*command);
//   CommandSchedule schedule = scheduler.finish();
//   for (size_t l = 0; l < schedule.layer_count(); ++l)
//     run_concurrently(schedule.layer(l));
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/command.h"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace luisa::compute {

/// One range a command reads or writes.
struct ResourceAccess {
  enum class Space : uint8_t { BUFFER, TEXTURE, HOST, GEOMETRY };
  Space space = Space::BUFFER;
  /// The resource's handle (0 for host memory).
  uint64_t handle = 0;
  /// [begin, end): bytes of a buffer, host addresses, or for a texture its
  /// levels (the whole texture: [0, UINT64_MAX)); meshes, accels and
  /// bindless arrays (GEOMETRY: what kernels reach through a handle of
  /// their own) are accessed whole.
  uint64_t begin = 0;
  uint64_t end = 0;
  bool write = false;
};

/// Appends what `command` reads and writes to `accesses`.
void collect_accesses(const Command &command, std::vector<ResourceAccess> &accesses);

/// Command indices grouped into layers, in execution order.
class CommandSchedule {
public:
  [[nodiscard]] size_t layer_count() const noexcept {
    return _layer_begin.empty() ? 0 : _layer_begin.size() - 1;
  }
  /// The commands of layer `index`, in list order.
  [[nodiscard]] std::span<const uint32_t> layer(size_t index) const noexcept {
    return {_order.data() + _layer_begin[index],
            _order.data() + _layer_begin[index + 1]};
  }
  /// The layer of command `command`.
  [[nodiscard]] uint32_t layer_of(size_t command) const noexcept {
    return _layer_of[command];
  }
  [[nodiscard]] size_t command_count() const noexcept { return _layer_of.size(); }

private:
  friend class CommandScheduler;
  std::vector<uint32_t> _order;
  std::vector<uint32_t> _layer_begin;
  std::vector<uint32_t> _layer_of;
};

/// Assigns commands to layers as they are added.
class CommandScheduler {
public:
  /// With `reorder` false every command gets a layer of its own: strictly
  /// sequential execution, for comparison and debugging.
  explicit CommandScheduler(bool reorder = true);
  ~CommandScheduler();
  CommandScheduler(CommandScheduler &&) noexcept;
  CommandScheduler &operator=(CommandScheduler &&) noexcept;

  /// Adds the next command; returns its layer.
  uint32_t add(const Command &command);
  /// Adds the next command by its accesses; returns its layer.
  uint32_t add(std::span<const ResourceAccess> accesses);
  /// The schedule of the commands added since the last finish(); the
  /// scheduler starts over.
  [[nodiscard]] CommandSchedule finish();

private:
  struct Impl;
  std::unique_ptr<Impl> _impl;
};

/// The default of StreamOption::reorder: true unless the environment sets
/// LUISA_COMMAND_REORDER=off (read once).
[[nodiscard]] bool command_reordering_default() noexcept;

} // namespace luisa::compute
