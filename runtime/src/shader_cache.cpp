//===- shader_cache.cpp - compiled kernels kept on disk --------------------===//

#include "luisa/runtime/shader_cache.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <system_error>
#include <unistd.h>
#include <vector>

namespace luisa::compute {

namespace {

constexpr char kMagic[8] = {'L', 'U', 'I', 'S', 'A', 'C', 'C', '1'};

/// FNV-1a, 64 bits, from `seed`: detects damage, not tampering.
uint64_t fnv1a(std::string_view data, uint64_t seed = 0xcbf29ce484222325ull) {
  uint64_t h = seed;
  for (unsigned char c : data) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

struct Header {
  char magic[8];
  uint64_t size;
  uint64_t checksum;
};

} // namespace

std::filesystem::path ShaderCache::default_directory() {
  if (const char *dir = std::getenv("LUISA_CACHE_DIR"); dir && *dir)
    return dir;
  if (const char *xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "luisa";
  if (const char *home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "luisa";
  return std::filesystem::temp_directory_path() / "luisa-cache";
}

ShaderCache::ShaderCache(std::filesystem::path directory, uint64_t max_bytes)
    : _directory{std::move(directory)}, _max_bytes{max_bytes} {
  const char *setting = std::getenv("LUISA_SHADER_CACHE");
  std::string_view value = setting ? setting : "";
  _enabled = !(value == "0" || value == "off" || value == "OFF");
  if (!_enabled)
    return;
  std::error_code error;
  std::filesystem::create_directories(_directory, error);
}

std::string ShaderCache::key(std::initializer_list<std::string_view> parts) {
  // Two independent hashes of the length-prefixed parts.
  std::string joined;
  for (std::string_view part : parts) {
    joined += std::to_string(part.size());
    joined += ':';
    joined += part;
  }
  char text[33];
  std::snprintf(text, sizeof(text), "%016llx%016llx",
                static_cast<unsigned long long>(fnv1a(joined)),
                static_cast<unsigned long long>(fnv1a(joined, 0x84222325cbf29ce4ull)));
  return text;
}

std::optional<std::string> ShaderCache::load(const std::string &key) {
  if (!_enabled) {
    ++_misses;
    return std::nullopt;
  }
  std::filesystem::path path = _directory / (key + ".bin");
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    ++_misses;
    return std::nullopt;
  }
  Header header{};
  std::string data;
  bool valid = bool(file.read(reinterpret_cast<char *>(&header), sizeof(header))) &&
               std::memcmp(header.magic, kMagic, sizeof(kMagic)) == 0 &&
               header.size < (uint64_t{1} << 34);
  if (valid) {
    data.resize(header.size);
    valid = bool(file.read(data.data(), std::streamsize(header.size))) &&
            file.peek() == std::ifstream::traits_type::eof() &&
            fnv1a(data) == header.checksum;
  }
  file.close();
  if (!valid) {
    std::error_code error;
    std::filesystem::remove(path, error);
    ++_corrupted;
    ++_misses;
    return std::nullopt;
  }
  // The modification time is the recency that eviction goes by.
  std::error_code error;
  std::filesystem::last_write_time(path, std::filesystem::file_time_type::clock::now(), error);
  ++_hits;
  return data;
}

void ShaderCache::store(const std::string &key, std::string_view data) {
  if (!_enabled)
    return;
  std::filesystem::path path = _directory / (key + ".bin");
  // Unique in the process (every instance shares the counter) and across
  // processes (the pid): concurrent writers never share a temporary file.
  static std::atomic<uint64_t> temporaries{0};
  std::filesystem::path temporary =
      _directory / (key + ".tmp." + std::to_string(::getpid()) + "." +
                    std::to_string(temporaries.fetch_add(1)));
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.size = data.size();
  header.checksum = fnv1a(data);
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file)
      return;
    file.write(reinterpret_cast<const char *>(&header), sizeof(header));
    file.write(data.data(), std::streamsize(data.size()));
    if (!file) {
      file.close();
      std::error_code error;
      std::filesystem::remove(temporary, error);
      return;
    }
  }
  // rename() replaces the entry atomically: readers see the old file or the
  // new one, never a mix.
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    return;
  }
  evict();
}

void ShaderCache::evict() {
  struct Entry {
    std::filesystem::path path;
    uint64_t size;
    std::filesystem::file_time_type time;
  };
  std::vector<Entry> entries;
  uint64_t total = 0;
  std::error_code error;
  for (const auto &item : std::filesystem::directory_iterator(_directory, error)) {
    if (item.path().extension() != ".bin")
      continue;
    std::error_code e;
    uint64_t size = item.file_size(e);
    auto time = item.last_write_time(e);
    if (e)
      continue;
    entries.push_back({item.path(), size, time});
    total += size;
  }
  if (total <= _max_bytes)
    return;
  std::sort(entries.begin(), entries.end(),
            [](const Entry &a, const Entry &b) { return a.time < b.time; });
  for (const Entry &entry : entries) {
    if (total <= _max_bytes)
      break;
    std::error_code e;
    if (std::filesystem::remove(entry.path, e))
      total -= entry.size;
  }
}

} // namespace luisa::compute
