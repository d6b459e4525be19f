//===- scheduling.cpp - command scheduling, streams and events ------------===//
//
// Random command lists (uploads, copies, kernel dispatches and downloads over
// random overlapping and disjoint ranges of a few buffers, downloads and
// uploads sharing host memory) run as one list, in dependency layers, and
// must leave exactly what running them one by one on the host leaves.
// Streams run concurrently, events order them, callbacks run after the
// commands before them.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <chrono>
#include <future>
#include <random>

using namespace conformance;

namespace {

constexpr size_t kBufferCount = 3;
constexpr size_t kElements = 256;
constexpr size_t kScratch = 512;

/// What a random list does, replayed on the host.
struct Model {
  std::vector<std::vector<uint32_t>> buffers =
      std::vector<std::vector<uint32_t>>(kBufferCount, std::vector<uint32_t>(kElements));
  std::vector<uint32_t> scratch = std::vector<uint32_t>(kScratch);
};

struct Range {
  size_t offset, count;
};

} // namespace

TEST_F(Conformance, RandomCommandListsMatchSequentialExecution) {
  // out[i] = in[i] * 3 + k, and in place: buffer[i] = buffer[i] * 5 + k.
  Kernel1D affine = [](BufferVar<uint> in, BufferVar<uint> out, UInt k) {
    UInt i = dispatch_id().x;
    out.write(i, in.read(i) * 3u + k);
  };
  Kernel1D in_place = [](BufferVar<uint> data, UInt k) {
    UInt i = dispatch_id().x;
    data.write(i, data.read(i) * 5u + k);
  };
  auto affine_shader = device().compile(affine);
  auto in_place_shader = device().compile(in_place);

  std::vector<Buffer<uint>> buffers;
  for (size_t b = 0; b < kBufferCount; ++b)
    buffers.push_back(device().create_buffer<uint>(kElements));

  for (uint32_t seed = 0; seed < 40; ++seed) {
    std::mt19937 random{seed};
    auto pick = [&](size_t n) {
      return std::uniform_int_distribution<size_t>(0, n - 1)(random);
    };
    auto range = [&](size_t limit) {
      size_t count = 1 + pick(std::min<size_t>(limit, 96));
      return Range{pick(limit - count + 1), count};
    };
    Model model;
    // Host memory the list reads: its own constant arrays and the scratch
    // array that downloads write.
    std::vector<std::vector<uint32_t>> sources;
    std::vector<uint32_t> scratch(kScratch);
    CommandList list;
    // Every buffer starts from known contents.
    for (size_t b = 0; b < kBufferCount; ++b) {
      auto &data = sources.emplace_back(kElements);
      for (uint32_t &x : data)
        x = uint32_t(random());
      model.buffers[b] = data;
      list << buffers[b].copy_from(data.data());
    }
    size_t commands = 10 + pick(40);
    for (size_t c = 0; c < commands; ++c) {
      size_t b = pick(kBufferCount);
      switch (pick(6)) {
      case 0: { // upload from a constant array
        Range r = range(kElements);
        auto &data = sources.emplace_back(r.count);
        for (uint32_t &x : data)
          x = uint32_t(random());
        std::copy(data.begin(), data.end(), model.buffers[b].begin() + r.offset);
        list << buffers[b].view(r.offset, r.count).copy_from(data.data());
        break;
      }
      case 1: { // upload from the scratch array (what a download wrote)
        Range r = range(kElements);
        size_t from = pick(kScratch - r.count + 1);
        std::copy_n(model.scratch.begin() + from, r.count,
                    model.buffers[b].begin() + r.offset);
        list << buffers[b].view(r.offset, r.count).copy_from(scratch.data() + from);
        break;
      }
      case 2: { // download into the scratch array
        Range r = range(kElements);
        size_t to = pick(kScratch - r.count + 1);
        std::copy_n(model.buffers[b].begin() + r.offset, r.count,
                    model.scratch.begin() + to);
        list << buffers[b].view(r.offset, r.count).copy_to(scratch.data() + to);
        break;
      }
      case 3: { // copy, possibly within one buffer, possibly overlapping
        size_t d = pick(kBufferCount);
        Range s = range(kElements);
        size_t to = pick(kElements - s.count + 1);
        std::vector<uint32_t> moved(model.buffers[b].begin() + s.offset,
                                    model.buffers[b].begin() + s.offset + s.count);
        std::copy(moved.begin(), moved.end(), model.buffers[d].begin() + to);
        list << buffers[d].view(to, s.count).copy_from(buffers[b].view(s.offset, s.count));
        break;
      }
      case 4: { // out = in * 3 + k between different buffers
        size_t d = (b + 1 + pick(kBufferCount - 1)) % kBufferCount;
        Range s = range(kElements);
        size_t to = pick(kElements - s.count + 1);
        uint32_t k = uint32_t(random());
        for (size_t i = 0; i < s.count; ++i)
          model.buffers[d][to + i] = model.buffers[b][s.offset + i] * 3u + k;
        list << affine_shader(buffers[b].view(s.offset, s.count),
                              buffers[d].view(to, s.count), k)
                    .dispatch(uint32_t(s.count));
        break;
      }
      default: { // in place
        Range r = range(kElements);
        uint32_t k = uint32_t(random());
        for (size_t i = 0; i < r.count; ++i)
          model.buffers[b][r.offset + i] = model.buffers[b][r.offset + i] * 5u + k;
        list << in_place_shader(buffers[b].view(r.offset, r.count), k)
                    .dispatch(uint32_t(r.count));
        break;
      }
      }
    }
    std::vector<std::vector<uint32_t>> results(kBufferCount,
                                               std::vector<uint32_t>(kElements));
    for (size_t b = 0; b < kBufferCount; ++b)
      list << buffers[b].copy_to(results[b].data());
    stream() << list.commit() << synchronize();
    for (size_t b = 0; b < kBufferCount; ++b)
      ASSERT_EQ(results[b], model.buffers[b]) << "seed " << seed << ", buffer " << b;
    ASSERT_EQ(scratch, model.scratch) << "seed " << seed << ", host scratch memory";
  }
}

TEST_F(Conformance, StreamsRunConcurrently) {
  // A callback on one stream waits for a callback on another: with streams
  // run one after the other it would time out.
  Stream first = device().create_stream();
  Stream second = device().create_stream();
  std::promise<void> second_ran;
  std::future<void> seen = second_ran.get_future();
  bool first_saw_second = false;
  first << [&] {
    first_saw_second =
        seen.wait_for(std::chrono::seconds(30)) == std::future_status::ready;
  };
  second << [&] { second_ran.set_value(); };
  first.synchronize();
  second.synchronize();
  EXPECT_TRUE(first_saw_second);
}

TEST_F(Conformance, EventsOrderStreams) {
  Kernel1D slow_fill = [](BufferVar<uint> out, UInt k) {
    UInt i = dispatch_id().x;
    UInt x = i;
    // Enough work that the other stream would otherwise copy before it ends.
    $for (j, range(0u, 2000u).unroll(1)) { x = x * 1664525u + 1013904223u; };
    out.write(i, x ^ k);
  };
  auto shader = device().compile(slow_fill);
  constexpr uint32_t n = 1 << 14;
  std::vector<uint32_t> expected(n);
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t x = i;
    for (int j = 0; j < 2000; ++j)
      x = x * 1664525u + 1013904223u;
    expected[i] = x ^ 0xabcdu;
  }
  Stream producer = device().create_stream();
  Stream consumer = device().create_stream();
  Event event = device().create_event();
  EXPECT_TRUE(event.is_completed()) << "an event never signalled is complete";
  consumer << event.wait() << synchronize(); // nothing to wait for
  for (int round = 0; round < 3; ++round) {
    auto data = device().create_buffer<uint>(n);
    auto copy = device().create_buffer<uint>(n);
    std::vector<uint32_t> got(n);
    producer << shader(data, 0xabcdu).dispatch(n) << event.signal();
    consumer << event.wait() << copy.copy_from(data) << copy.copy_to(got.data());
    consumer.synchronize();
    EXPECT_TRUE(event.is_completed());
    ASSERT_EQ(got, expected) << "round " << round;
  }
  // The host waits for a signal.
  auto data = device().create_buffer<uint>(n);
  std::vector<uint32_t> got(n);
  producer << shader(data, 0xabcdu).dispatch(n) << data.copy_to(got.data())
           << event.signal();
  event.synchronize();
  EXPECT_TRUE(event.is_completed());
  EXPECT_EQ(got, expected);
  producer.synchronize();
}

TEST_F(Conformance, CallbacksRunAfterTheCommandsBeforeThem) {
  auto buffer = device().create_buffer<uint>(4096);
  std::vector<uint32_t> in(4096), out(4096);
  for (uint32_t i = 0; i < in.size(); ++i)
    in[i] = i * 7u;
  std::vector<uint32_t> seen;
  Event event = device().create_event();
  // The callback sees the download's bytes; a signal after the callback
  // happens after it has run.
  stream() << buffer.copy_from(in.data()) << buffer.copy_to(out.data())
           << [&] { seen = out; } << event.signal();
  event.synchronize();
  EXPECT_EQ(seen, in);
  stream().synchronize();
}

TEST_F(Conformance, StreamsWithoutReorderingGiveTheSameResults) {
  Stream sequential = device().create_stream(StreamOption{.reorder = false});
  auto buffer = device().create_buffer<uint>(1024);
  std::vector<uint32_t> a(1024, 1u), b(512, 2u), out(1024);
  sequential << buffer.copy_from(a.data())
             << buffer.view(256, 512).copy_from(b.data())
             << buffer.copy_to(out.data()) << synchronize();
  for (size_t i = 0; i < out.size(); ++i)
    ASSERT_EQ(out[i], i >= 256 && i < 768 ? 2u : 1u) << i;
}

namespace {

uint64_t statistic(const std::string &name) {
  for (const auto &[key, value] : device().impl()->statistics())
    if (key == name)
      return value;
  ADD_FAILURE() << "the backend reports no statistic " << name;
  return 0;
}

/// The layers the backend made of `list`.
uint64_t layers_of(CommandList list) {
  uint64_t before = statistic("scheduler.layers");
  stream() << std::move(list) << synchronize();
  return statistic("scheduler.layers") - before;
}

} // namespace

TEST_F(Conformance, DisjointRangesRunInOneLayerAndOverlappingOnesDoNot) {
  Kernel1D increment = [](BufferVar<uint> data) {
    UInt i = dispatch_id().x;
    data.write(i, data.read(i) + 1u);
  };
  auto shader = device().compile(increment);
  auto buffer = device().create_buffer<uint>(1024);
  std::vector<uint32_t> host(1024, 5u), out(1024);
  // Eight uploads, then eight dispatches, on disjoint ranges: two layers.
  CommandList disjoint;
  for (uint32_t i = 0; i < 8; ++i)
    disjoint << buffer.view(i * 128, 128).copy_from(host.data() + i * 128);
  for (uint32_t i = 0; i < 8; ++i)
    disjoint << shader(buffer.view(i * 128, 128)).dispatch(128);
  EXPECT_EQ(layers_of(disjoint.commit()), 2u);
  // The same dispatches over ranges that overlap their neighbours: each
  // waits for the one before.
  CommandList overlapping;
  for (uint32_t i = 0; i < 7; ++i)
    overlapping << shader(buffer.view(i * 128, 192)).dispatch(192);
  EXPECT_EQ(layers_of(overlapping.commit()), 7u);
  stream() << buffer.copy_to(out.data()) << synchronize();
  std::vector<uint32_t> expected(1024, 6u);
  for (uint32_t d = 0; d < 7; ++d)
    for (uint32_t i = d * 128; i < d * 128 + 192; ++i)
      ++expected[i];
  EXPECT_EQ(out, expected);
}
