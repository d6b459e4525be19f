//===- barriers.cpp - block barriers and shared memory --------------------===//

#include "conformance.h"

using namespace conformance;

TEST_F(Conformance, BlockReductionWithBarriers) {
  // A tree reduction in shared memory: log2(256) rounds, each ended by a
  // barrier in a loop; then every thread reads the block's total.
  Kernel1D kernel = [](BufferUInt in, BufferUInt totals, BufferUInt check) {
    Shared<uint> tile{256};
    UInt t = thread_id().x;
    tile[t] = in.read(dispatch_id().x);
    barrier();
    UInt stride = 128u;
    $while (stride > 0u) {
      $if (t < stride) { tile[t] = tile[t] + tile[t + stride]; };
      barrier();
      stride = stride >> 1u;
    };
    $if (t == 0u) { totals.write(block_id().x, tile[0u]); };
    check.write(dispatch_id().x, tile[0u]);
  };
  auto shader = device().compile(kernel);
  constexpr uint32_t blocks = 64, n = blocks * 256;
  std::vector<uint32_t> data(n);
  for (uint32_t i = 0; i < n; ++i)
    data[i] = i * 2654435761u >> 20;
  auto in = upload(data);
  auto totals = zeros<uint32_t>(blocks);
  auto check = zeros<uint32_t>(n);
  stream() << shader(in, totals, check).dispatch(n) << synchronize();
  std::vector<uint32_t> got = download(totals);
  std::vector<uint32_t> seen = download(check);
  for (uint32_t b = 0; b < blocks; ++b) {
    uint32_t want = 0;
    for (uint32_t i = 0; i < 256; ++i)
      want += data[b * 256 + i];
    ASSERT_EQ(got[b], want) << "block " << b;
    for (uint32_t i = 0; i < 256; ++i)
      ASSERT_EQ(seen[b * 256 + i], want) << "thread " << i << " of block " << b;
  }
}

TEST_F(Conformance, BarrierInTwoDimensionalBlocks) {
  // Each 16x16 block transposes its tile through shared memory.
  Kernel2D kernel = [](BufferFloat in, BufferFloat out) {
    Shared<float> tile{256};
    UInt2 t = thread_id().xy();
    UInt2 p = dispatch_id().xy();
    UInt width = dispatch_size().x;
    tile[t.y * 16u + t.x] = in.read(p.y * width + p.x);
    barrier();
    UInt2 origin = block_id().xy() * 16u;
    out.write((origin.y + t.y) * width + origin.x + t.x, tile[t.x * 16u + t.y]);
  };
  auto shader = device().compile(kernel);
  constexpr uint32_t w = 64, h = 48;
  std::vector<float> data(w * h);
  for (uint32_t i = 0; i < w * h; ++i)
    data[i] = float(i);
  auto in = upload(data);
  auto out = zeros<float>(w * h);
  stream() << shader(in, out).dispatch(w, h) << synchronize();
  std::vector<float> got = download(out);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      uint32_t ox = x / 16 * 16, oy = y / 16 * 16, tx = x % 16, ty = y % 16;
      // out(origin + t) = in(origin + t.yx)
      ASSERT_EQ(got[y * w + x], data[(oy + tx) * w + ox + ty]) << x << ", " << y;
    }
}
