//===- CommandSchedulerTest.cpp - dependency layers ------------------------===//
//
// The layering rules on hand-written lists, then a property test over random
// lists: every conflicting pair is ordered by layer, and every command above
// layer 0 conflicts with a command of the layer just below (nothing waits
// longer than it must).
//
//===----------------------------------------------------------------------===//

#include <luisa/runtime/rhi/command_scheduler.h>

#include <gtest/gtest.h>

#include <chrono>
#include <random>

using namespace luisa::compute;

namespace {

std::unique_ptr<Command> upload(uint64_t buffer, size_t offset, size_t size,
                                const void *host) {
  return std::make_unique<BufferUploadCommand>(buffer, offset, size, host);
}

std::unique_ptr<Command> download(uint64_t buffer, size_t offset, size_t size,
                                  void *host) {
  return std::make_unique<BufferDownloadCommand>(buffer, offset, size, host);
}

std::unique_ptr<Command> copy(uint64_t src, size_t src_offset, uint64_t dst,
                              size_t dst_offset, size_t size) {
  return std::make_unique<BufferCopyCommand>(src, dst, src_offset, dst_offset, size);
}

/// A dispatch reading `in` and writing `out`, each a byte range of a buffer.
std::unique_ptr<Command> dispatch(uint64_t in, size_t in_offset, uint64_t out,
                                  size_t out_offset, size_t size,
                                  ResourceUsage out_usage = ResourceUsage::WRITE) {
  auto command = std::make_unique<ShaderDispatchCommand>(1, "kernel");
  command->encode_buffer(in, in_offset, size, 4);
  command->set_usage(0, ResourceUsage::READ);
  command->encode_buffer(out, out_offset, size, 4);
  command->set_usage(1, out_usage);
  uint32_t value = 7;
  command->encode_uniform(&value, sizeof(value), alignof(uint32_t));
  return command;
}

std::vector<uint32_t> layers_of(const std::vector<std::unique_ptr<Command>> &list,
                                bool reorder = true) {
  CommandScheduler scheduler{reorder};
  for (const auto &command : list)
    scheduler.add(*command);
  CommandSchedule schedule = scheduler.finish();
  std::vector<uint32_t> layers;
  for (size_t i = 0; i < schedule.command_count(); ++i)
    layers.push_back(schedule.layer_of(i));
  return layers;
}

} // namespace

TEST(CommandScheduler, GeometryBuildsFollowTheirInputsAndPrecedeTheirUsers) {
  // Buffers 1 (vertices) and 2 (triangles) of mesh 10, buffers 3 and 4 of
  // mesh 11, accel 20 over both; a dispatch reads the accel, another
  // rewrites the vertices after the build.
  char host[64];
  auto build_mesh = [](uint64_t mesh, uint64_t vertices, uint64_t triangles) {
    return std::make_unique<MeshBuildCommand>(mesh, AccelBuildRequest::PREFER_UPDATE, vertices, 0,
                                              48, 16, triangles, 0, 12);
  };
  std::vector<AccelInstance> instances(2);
  instances[0].mesh = 10;
  instances[1].mesh = 11;
  auto trace = std::make_unique<ShaderDispatchCommand>(1, "trace");
  trace->encode_accel(20);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(upload(1, 0, 48, host));
  list.push_back(build_mesh(10, 1, 2));
  list.push_back(build_mesh(11, 3, 4));
  list.push_back(std::make_unique<AccelBuildCommand>(20, AccelBuildRequest::PREFER_UPDATE, instances));
  list.push_back(std::move(trace));
  list.push_back(dispatch(5, 0, 1, 0, 48));
  // The snapshot of buffer 1 is taken before the dispatch rewrites it; the
  // accel waits for both meshes; the trace for the accel.
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 1, 0, 2, 3, 2}));
}

TEST(CommandScheduler, DisjointRangesOfOneBufferShareALayer) {
  std::vector<char> host(4096);
  std::vector<std::unique_ptr<Command>> list;
  for (size_t i = 0; i < 8; ++i)
    list.push_back(upload(10, i * 256, 256, host.data() + i * 256));
  EXPECT_EQ(layers_of(list), std::vector<uint32_t>(8, 0));
}

TEST(CommandScheduler, OverlappingWritesAreOrdered) {
  std::vector<char> a(512), b(512);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(upload(10, 0, 256, a.data()));
  list.push_back(upload(10, 255, 256, b.data())); // one byte in common
  list.push_back(upload(10, 510, 1, b.data()));   // overlaps only the second
  list.push_back(upload(10, 600, 8, b.data()));   // disjoint from all
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 1, 2, 0}));
}

TEST(CommandScheduler, ReadsShareALayerAndWaitForWrites) {
  std::vector<char> in(64), out0(64), out1(64), out2(64);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(upload(1, 0, 64, in.data()));     // W buffer 1
  list.push_back(download(1, 0, 64, out0.data())); // R buffer 1
  list.push_back(download(1, 0, 64, out1.data())); // R buffer 1
  list.push_back(upload(1, 0, 64, in.data()));     // W after the reads
  list.push_back(download(1, 0, 64, out2.data()));
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 1, 1, 2, 3}));
}

TEST(CommandScheduler, DispatchesUseTheirArgumentsUsage) {
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(dispatch(1, 0, 2, 0, 64));   // reads 1, writes 2
  list.push_back(dispatch(1, 0, 3, 0, 64));   // reads 1, writes 3: independent
  list.push_back(dispatch(2, 0, 4, 0, 64));   // reads 2: after the first
  list.push_back(dispatch(5, 0, 1, 32, 32));  // writes 1 [32,64): after both readers
  list.push_back(dispatch(6, 0, 7, 0, 64, ResourceUsage::NONE)); // touches only 6
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 0, 1, 1, 0}));
}

TEST(CommandScheduler, IndirectReadsOrderDispatchesLikeArgumentReads) {
  // What a bindless array's buffer slots held by address add to a dispatch.
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(dispatch(1, 0, 2, 0, 64));  // writes 2 [0,64)
  auto reader = [](size_t offset) {
    auto command = dispatch(8, 0, 100 + offset, 0, 16);
    static_cast<ShaderDispatchCommand &>(*command).add_indirect_read(2, offset, 32);
    return command;
  };
  list.push_back(reader(32));  // reads 2 [32,64) indirectly: after the writer
  list.push_back(reader(64));  // reads 2 [64,96): beside it
  list.push_back(dispatch(3, 0, 2, 80, 8));  // writes 2 [80,88): after the second reader
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 1, 0, 1}));
}

TEST(CommandScheduler, CopiesReadTheSourceAndWriteTheDestination) {
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(copy(1, 0, 2, 0, 128));
  list.push_back(copy(1, 0, 3, 0, 128));   // reads 1 again: same layer
  list.push_back(copy(2, 64, 1, 256, 64)); // reads 2 (written), writes 1 elsewhere
  list.push_back(copy(3, 0, 1, 0, 16));    // writes 1 [0,16): after the reads of 1
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 0, 1, 1}));
}

TEST(CommandScheduler, HostMemoryIsAResource) {
  std::vector<char> host(256);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(download(1, 0, 128, host.data()));
  list.push_back(upload(2, 0, 128, host.data() + 64)); // reads what was written
  list.push_back(upload(3, 0, 64, host.data() + 128)); // host bytes untouched
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 1, 0}));
}

TEST(CommandScheduler, TexturesAreOneResource) {
  std::vector<char> a(64), b(64), c(64);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(std::make_unique<TextureUploadCommand>(9, 64, a.data()));
  list.push_back(std::make_unique<TextureDownloadCommand>(9, 64, b.data()));
  list.push_back(std::make_unique<TextureDownloadCommand>(9, 64, c.data()));
  list.push_back(std::make_unique<TextureUploadCommand>(8, 64, a.data()));
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 1, 1, 0}));
}

TEST(CommandScheduler, EmptyRangesConflictWithNothing) {
  std::vector<char> host(64);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(upload(1, 0, 64, host.data()));
  list.push_back(upload(1, 0, 0, host.data()));
  list.push_back(copy(1, 0, 1, 0, 0));
  EXPECT_EQ(layers_of(list), (std::vector<uint32_t>{0, 0, 0}));
}

TEST(CommandScheduler, WithoutReorderingEveryCommandHasItsOwnLayer) {
  std::vector<char> host(4096);
  std::vector<std::unique_ptr<Command>> list;
  for (size_t i = 0; i < 5; ++i)
    list.push_back(upload(10, i * 256, 256, host.data() + i * 256));
  EXPECT_EQ(layers_of(list, false), (std::vector<uint32_t>{0, 1, 2, 3, 4}));
}

TEST(CommandScheduler, LayersListCommandsInOrder) {
  std::vector<char> host(64);
  std::vector<std::unique_ptr<Command>> list;
  list.push_back(upload(1, 0, 64, host.data()));
  list.push_back(upload(2, 0, 64, host.data()));
  list.push_back(copy(1, 0, 3, 0, 64));
  list.push_back(upload(4, 0, 64, host.data()));
  CommandScheduler scheduler;
  for (const auto &command : list)
    scheduler.add(*command);
  CommandSchedule schedule = scheduler.finish();
  ASSERT_EQ(schedule.layer_count(), 2u);
  auto first = schedule.layer(0), second = schedule.layer(1);
  EXPECT_EQ(std::vector<uint32_t>(first.begin(), first.end()),
            (std::vector<uint32_t>{0, 1, 3}));
  EXPECT_EQ(std::vector<uint32_t>(second.begin(), second.end()),
            (std::vector<uint32_t>{2}));
  // The scheduler starts over after finish().
  scheduler.add(*list[2]);
  EXPECT_EQ(scheduler.finish().layer_of(0), 0u);
}

namespace {

bool overlap(const ResourceAccess &a, const ResourceAccess &b) {
  return a.space == b.space && a.handle == b.handle && a.begin < b.end &&
         b.begin < a.end;
}

bool conflict(const std::vector<ResourceAccess> &a,
              const std::vector<ResourceAccess> &b) {
  for (const ResourceAccess &x : a)
    for (const ResourceAccess &y : b)
      if ((x.write || y.write) && overlap(x, y))
        return true;
  return false;
}

} // namespace

TEST(CommandScheduler, RandomListsAreOrderedExactlyWhereTheyConflict) {
  for (uint32_t seed = 0; seed < 200; ++seed) {
    std::mt19937 random{seed};
    auto pick = [&](uint64_t n) {
      return std::uniform_int_distribution<uint64_t>(0, n - 1)(random);
    };
    size_t count = 1 + pick(60);
    std::vector<std::vector<ResourceAccess>> commands(count);
    CommandScheduler scheduler;
    std::vector<uint32_t> layer(count);
    for (size_t i = 0; i < count; ++i) {
      size_t accesses = 1 + pick(3);
      for (size_t a = 0; a < accesses; ++a) {
        uint64_t begin = pick(256), end = begin + 1 + pick(64);
        auto space = pick(5) == 0 ? ResourceAccess::Space::HOST
                                  : ResourceAccess::Space::BUFFER;
        commands[i].push_back({space, pick(3), begin, end, pick(2) == 0});
      }
      layer[i] = scheduler.add(commands[i]);
    }
    CommandSchedule schedule = scheduler.finish();
    for (size_t j = 0; j < count; ++j) {
      EXPECT_EQ(schedule.layer_of(j), layer[j]);
      bool below = layer[j] == 0;
      for (size_t i = 0; i < j; ++i) {
        if (conflict(commands[i], commands[j])) {
          EXPECT_LT(layer[i], layer[j]) << "seed " << seed << ": " << i << " -> " << j;
          below |= layer[i] + 1 == layer[j];
        }
      }
      EXPECT_TRUE(below) << "seed " << seed << ": command " << j
                         << " waits longer than its dependencies need";
    }
  }
}
