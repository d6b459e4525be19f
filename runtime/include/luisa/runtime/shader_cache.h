//===- shader_cache.h - compiled kernels kept on disk -----------*- C++ -*-===//
//
// Backends keep what compiling a kernel produced (an OpenCL program
// binary, ...) in a ShaderCache, under a key made of everything the
// artifact depends on. Entries are files written atomically (a temporary
// file renamed into place), so processes sharing the directory never see a
// partial entry; each starts with a header holding its size and a checksum,
// and an entry that fails the check is removed and reported as a miss. When
// the directory grows beyond its size limit, the least recently used
// entries go. See docs/runtime.md, "Shader cache".
//
//===----------------------------------------------------------------------===//

#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

namespace luisa::compute {

class ShaderCache {
public:
  /// LUISA_CACHE_DIR, else $XDG_CACHE_HOME/luisa, else ~/.cache/luisa.
  [[nodiscard]] static std::filesystem::path default_directory();

  /// A cache in `directory` (created when missing) of at most `max_bytes`.
  /// LUISA_SHADER_CACHE=off (or 0) turns every cache off: loads miss and
  /// stores do nothing (what benchmarks of cold compiles set).
  explicit ShaderCache(std::filesystem::path directory,
                       uint64_t max_bytes = uint64_t{1} << 30);

  /// A key from the parts an artifact depends on (backend, device,
  /// compiler version, options, the kernel's IR or source): 32 hex digits.
  [[nodiscard]] static std::string key(std::initializer_list<std::string_view> parts);

  /// The entry for `key`, or nothing (missing, or corrupted and removed).
  [[nodiscard]] std::optional<std::string> load(const std::string &key);
  /// Stores an entry; failures (a read-only directory, a full disk) leave
  /// the cache without it and are not errors.
  void store(const std::string &key, std::string_view data);

  [[nodiscard]] const std::filesystem::path &directory() const noexcept {
    return _directory;
  }
  [[nodiscard]] uint64_t hits() const noexcept { return _hits; }
  [[nodiscard]] uint64_t misses() const noexcept { return _misses; }
  /// Entries found damaged (truncated, wrong checksum) and removed.
  [[nodiscard]] uint64_t corrupted() const noexcept { return _corrupted; }

private:
  void evict();

  std::filesystem::path _directory;
  uint64_t _max_bytes;
  bool _enabled = true;
  std::atomic<uint64_t> _hits{0}, _misses{0}, _corrupted{0};
};

} // namespace luisa::compute
