//===- threads.cpp - thread queries in 1, 2 and 3 dimensions --------------===//

#include "conformance.h"

using namespace conformance;

namespace {

template <typename K>
void check_queries(K &kernel, luisa::uint3 size, luisa::uint3 block) {
  auto shader = device().compile(kernel);
  size_t n = size_t(size.x) * size.y * size.z;
  auto out = zeros<luisa::uint4>(n * 5);
  if constexpr (requires { shader(out).dispatch(size.x); })
    stream() << shader(out).dispatch(size.x) << synchronize();
  else if constexpr (requires { shader(out).dispatch(size.x, size.y); })
    stream() << shader(out).dispatch(size.x, size.y) << synchronize();
  else
    stream() << shader(out).dispatch(size.x, size.y, size.z) << synchronize();
  std::vector<luisa::uint4> got = download(out);
  for (uint32_t z = 0; z < size.z; ++z)
    for (uint32_t y = 0; y < size.y; ++y)
      for (uint32_t x = 0; x < size.x; ++x) {
        size_t i = (size_t(z) * size.y + y) * size.x + x;
        uint32_t id[3] = {x, y, z}, sz[3] = {size.x, size.y, size.z},
                 bs[3] = {block.x, block.y, block.z};
        for (int d = 0; d < 3; ++d) {
          ASSERT_EQ(got[i * 5][d], id[d]) << "dispatch_id";
          ASSERT_EQ(got[i * 5 + 1][d], id[d] % bs[d]) << "thread_id";
          ASSERT_EQ(got[i * 5 + 2][d], id[d] / bs[d]) << "block_id";
          ASSERT_EQ(got[i * 5 + 3][d], sz[d]) << "dispatch_size";
          ASSERT_EQ(got[i * 5 + 4][d], bs[d]) << "block_size";
        }
      }
}

} // namespace

#define THREAD_QUERY_BODY                                                       \
  UInt3 d = dispatch_id();                                                      \
  UInt3 s = dispatch_size();                                                    \
  UInt i = ((d.z * s.y + d.y) * s.x + d.x) * 5u;                                \
  out.write(i, make_uint4(d, 0u));                                              \
  out.write(i + 1u, make_uint4(thread_id(), 0u));                               \
  out.write(i + 2u, make_uint4(block_id(), 0u));                                \
  out.write(i + 3u, make_uint4(s, 0u));                                         \
  out.write(i + 4u, make_uint4(block_size(), 0u));

TEST_F(Conformance, ThreadQueriesWithPartialBlocks) {
  Kernel1D k1 = [](BufferVar<luisa::uint4> out) { THREAD_QUERY_BODY };
  check_queries(k1, {1000u, 1u, 1u}, {256u, 1u, 1u});
  Kernel2D k2 = [](BufferVar<luisa::uint4> out) { THREAD_QUERY_BODY };
  check_queries(k2, {37u, 29u, 1u}, {16u, 16u, 1u});
  Kernel3D k3 = [](BufferVar<luisa::uint4> out) { THREAD_QUERY_BODY };
  check_queries(k3, {9u, 10u, 17u}, {8u, 8u, 8u});
}
