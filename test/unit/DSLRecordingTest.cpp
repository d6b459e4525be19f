//===- DSLRecordingTest.cpp - recording from several threads --------------===//
//
// Kernels may be recorded on several threads at once, sharing callables;
// every recording verifies and is the same as a single-threaded one.
//
//===----------------------------------------------------------------------===//

#include <luisa/dsl/syntax.h>

#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <thread>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

/// The IR with function names' unique numbers removed.
std::string normalized(const std::string &ir) {
  return std::regex_replace(ir, std::regex("_[0-9]+\\b"), "_N");
}

std::string record_kernel(const Callable<float(float)> &shared, int variant) {
  Kernel1D k{"work", [&](BufferFloat buffer, Float scale) {
    UInt i = dispatch_id().x;
    Float x = buffer.read(i);
    $for (j, 0, 8) {
      $if (x > cast<float>(j)) {
        x = shared(x) * scale;
      } $else {
        x += cast<float>(variant);
      };
    };
    buffer.write(i, x);
  }};
  return k.dump();
}

TEST(DSLRecordingTest, KernelsRecordConcurrently) {
  Callable<float(float)> shared{"shared", [](Float x) { return sqrt(x) + 1.f; }};
  std::vector<std::string> expected;
  for (int variant = 0; variant < 4; ++variant)
    expected.push_back(normalized(record_kernel(shared, variant)));

  constexpr int threads = 4, rounds = 25;
  std::vector<std::vector<std::string>> results(threads);
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t)
    workers.emplace_back([&, t] {
      for (int r = 0; r < rounds; ++r)
        results[t].push_back(record_kernel(shared, t));
    });
  for (auto &w : workers)
    w.join();

  std::set<std::string> names;
  for (int t = 0; t < threads; ++t) {
    ASSERT_EQ(results[t].size(), size_t(rounds));
    for (const std::string &ir : results[t]) {
      EXPECT_EQ(normalized(ir), expected[t]);
      std::smatch m;
      ASSERT_TRUE(std::regex_search(ir, m, std::regex("@work_[0-9]+")));
      names.insert(m.str());
    }
  }
  // Every kernel got its own symbol.
  EXPECT_EQ(names.size(), size_t(threads * rounds));
}

TEST(DSLRecordingTest, ErrorsLeaveTheThreadReadyForTheNextRecording) {
  EXPECT_THROW((Kernel1D{[](Float x) { $break; }}), DslError);
  // A failed recording leaves no builder behind.
  EXPECT_EQ(detail::FunctionBuilder::current_or_null(), nullptr);
  Kernel1D ok{[](BufferFloat b) { b.write(0u, 1.f); }};
  EXPECT_NE(ok.dump().find("luisa.buffer_write"), std::string::npos);
}

TEST(DSLRecordingTest, HostTypesMatchTheKernelLayout) {
  EXPECT_EQ(Type::of<float3>()->size(), sizeof(float3));
  EXPECT_EQ(Type::of<float3>()->alignment(), alignof(float3));
  EXPECT_EQ(Type::of<float4x4>()->size(), sizeof(float4x4));
  EXPECT_EQ(Type::of<bool3>()->size(), sizeof(bool3));
  using Float3Array = std::array<float3, 3>;
  EXPECT_EQ(Type::of<Float3Array>()->size(), sizeof(Float3Array));
  EXPECT_EQ(Type::of<half2>()->size(), sizeof(half2));
  EXPECT_EQ(Type::of<float3>(), Type::vector(Type::of<float>(), 3));
  EXPECT_EQ(Type::of<Buffer<float3>>()->element(), Type::of<float3>());
  EXPECT_EQ(Type::of<float3>()->description(), "vector<float,3>");
  EXPECT_THROW(Type::vector(Type::of<float>(), 5), std::invalid_argument);
  EXPECT_THROW(Type::structure("Empty", {}), std::invalid_argument);
}

} // namespace
