//===- ShaderCacheTest.cpp - the on-disk cache of compiled kernels --------===//

#include <luisa/runtime/shader_cache.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

using namespace luisa::compute;

namespace {

struct TemporaryDirectory {
  std::filesystem::path path;
  TemporaryDirectory() {
    path = std::filesystem::temp_directory_path() /
           ("luisa-shader-cache-test-" + std::to_string(::getpid()) + "-" +
            std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    std::filesystem::create_directories(path);
  }
  ~TemporaryDirectory() {
    std::error_code error;
    std::filesystem::remove_all(path, error);
  }
};

} // namespace

TEST(ShaderCache, KeysDependOnEveryPart) {
  std::string k = ShaderCache::key({"opencl", "device", "options", "source"});
  EXPECT_EQ(k.size(), 32u);
  EXPECT_EQ(k, ShaderCache::key({"opencl", "device", "options", "source"}));
  EXPECT_NE(k, ShaderCache::key({"opencl", "device", "options", "source "}));
  EXPECT_NE(k, ShaderCache::key({"opencl", "device", "option", "ssource"}));
  EXPECT_NE(k, ShaderCache::key({"cpu", "device", "options", "source"}));
}

TEST(ShaderCache, EntriesRoundTripAcrossInstances) {
  TemporaryDirectory dir;
  std::string data(100000, '\0');
  for (size_t i = 0; i < data.size(); ++i)
    data[i] = char(i * 7);
  std::string key = ShaderCache::key({"a"});
  {
    ShaderCache cache{dir.path};
    EXPECT_FALSE(cache.load(key));
    EXPECT_EQ(cache.misses(), 1u);
    cache.store(key, data);
  }
  ShaderCache other{dir.path}; // another process would see the same
  EXPECT_EQ(other.load(key), data);
  EXPECT_EQ(other.hits(), 1u);
  // No temporary file is left behind.
  for (const auto &item : std::filesystem::directory_iterator(dir.path))
    EXPECT_EQ(item.path().extension(), ".bin") << item.path();
}

TEST(ShaderCache, DamagedEntriesAreRemovedAndMissed) {
  TemporaryDirectory dir;
  ShaderCache cache{dir.path};
  std::string key = ShaderCache::key({"damaged"});
  std::filesystem::path file = dir.path / (key + ".bin");
  auto damage = [&](auto edit) {
    cache.store(key, std::string(4096, 'x'));
    ASSERT_TRUE(std::filesystem::exists(file));
    edit();
    EXPECT_FALSE(cache.load(key));
    EXPECT_FALSE(std::filesystem::exists(file));
  };
  // A flipped byte in the data: the checksum catches it.
  damage([&] {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('y');
  });
  // Truncated.
  damage([&] { std::filesystem::resize_file(file, 1000); });
  // Not a cache file at all.
  damage([&] { std::ofstream(file, std::ios::trunc) << "garbage"; });
  EXPECT_EQ(cache.corrupted(), 3u);
  // After the damage, storing again works.
  cache.store(key, "fine");
  EXPECT_EQ(cache.load(key), "fine");
}

TEST(ShaderCache, TheLeastRecentlyUsedEntriesAreEvicted) {
  TemporaryDirectory dir;
  ShaderCache cache{dir.path, /*max_bytes=*/3 * 1100};
  std::string payload(1000, 'p');
  std::vector<std::string> keys;
  for (int i = 0; i < 3; ++i) {
    keys.push_back(ShaderCache::key({"entry", std::to_string(i)}));
    cache.store(keys.back(), payload);
    // File times need to differ for the order to be defined.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Use the first entry: now the second is the least recently used.
  EXPECT_TRUE(cache.load(keys[0]));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  cache.store(ShaderCache::key({"entry", "3"}), payload);
  EXPECT_TRUE(cache.load(keys[0]));
  EXPECT_FALSE(cache.load(keys[1]));
  EXPECT_TRUE(cache.load(keys[2]));
}

TEST(ShaderCache, ConcurrentWritersNeverLeaveAPartialEntry) {
  TemporaryDirectory dir;
  std::string key = ShaderCache::key({"shared"});
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t)
    writers.emplace_back([&, t] {
      ShaderCache cache{dir.path}; // one instance per thread, as per device
      for (int i = 0; i < 50; ++i) {
        cache.store(key, std::string(20000 + t, char('a' + t)));
        if (std::optional<std::string> got = cache.load(key)) {
          // Whatever a reader gets is one writer's whole entry.
          ASSERT_GE(got->size(), 20000u);
          ASSERT_EQ(got->find_first_not_of(got->front()), std::string::npos);
          ASSERT_EQ(got->size(), 20000u + size_t(got->front() - 'a'));
        }
      }
      EXPECT_EQ(cache.corrupted(), 0u);
    });
  for (std::thread &w : writers)
    w.join();
  ShaderCache cache{dir.path};
  EXPECT_TRUE(cache.load(key));
  EXPECT_EQ(cache.corrupted(), 0u);
}

TEST(ShaderCache, CanBeTurnedOff) {
  TemporaryDirectory dir;
  std::string key = ShaderCache::key({"off"});
  setenv("LUISA_SHADER_CACHE", "off", 1);
  {
    ShaderCache cache{dir.path};
    cache.store(key, "data");
    EXPECT_FALSE(cache.load(key));
  }
  unsetenv("LUISA_SHADER_CACHE");
  ShaderCache cache{dir.path};
  EXPECT_FALSE(cache.load(key)); // nothing was written
  cache.store(key, "data");
  EXPECT_EQ(cache.load(key), "data");
}
