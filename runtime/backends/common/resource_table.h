//===- resource_table.h - a backend's resources by handle ------*- C++ -*-===//
//
// Every backend keeps its buffers, textures, streams, shaders and events in
// tables from handle to a shared pointer: a command that was accepted holds
// the resources it uses, so destroying a handle only drops the table's
// reference. Removal hands the resource back, so that the caller releases
// it (which may wait, as a stream draining its queue does) outside the
// table's lock.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <unordered_map>

namespace luisa::compute::backend {

template <typename T>
class ResourceTable {
public:
  void insert(uint64_t handle, std::shared_ptr<T> resource) {
    std::unique_lock lock{_mutex};
    _resources.emplace(handle, std::move(resource));
  }
  /// The resource, or null when the handle was destroyed or never created.
  [[nodiscard]] std::shared_ptr<T> find(uint64_t handle) const {
    std::shared_lock lock{_mutex};
    auto it = _resources.find(handle);
    return it == _resources.end() ? nullptr : it->second;
  }
  /// Removes the handle and returns its resource (null if there was none).
  std::shared_ptr<T> take(uint64_t handle) noexcept {
    std::unique_lock lock{_mutex};
    auto it = _resources.find(handle);
    if (it == _resources.end())
      return nullptr;
    std::shared_ptr<T> resource = std::move(it->second);
    _resources.erase(it);
    return resource;
  }
  /// Removes every resource (releasing them outside the lock).
  void clear() noexcept {
    std::unordered_map<uint64_t, std::shared_ptr<T>> resources;
    {
      std::unique_lock lock{_mutex};
      resources.swap(_resources);
    }
  }

private:
  mutable std::shared_mutex _mutex;
  std::unordered_map<uint64_t, std::shared_ptr<T>> _resources;
};

} // namespace luisa::compute::backend
