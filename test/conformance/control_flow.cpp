//===- control_flow.cpp - every control-flow form -------------------------===//
//
// Kernels with nested $if/$elif/$else, $loop, $while, $for (up, down,
// unsigned, unrolled), $switch with $break, and $break/$continue/$return at
// depth, compared with the same program on the host.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

using namespace conformance;

namespace {

int host_program(int n) {
  int result = 0;
  for (int j = 0; j < n % 23; ++j) {
    if (j % 3 == 0)
      continue;
    switch (j % 4) {
    case 0:
      result += 1;
      break;
    case 1:
      result += j;
      break;
    case 2:
      if (result > 40)
        goto done; // a $break of the enclosing loop from inside the switch
      result *= 2;
      break;
    default:
      result ^= j;
      break;
    }
    int k = 0;
    while (true) {
      k += 1;
      if (k > j)
        break;
      if (k % 2 == 1)
        continue;
      result += k;
    }
  }
done:
  for (int down = 10; down > n % 7; down -= 3)
    result -= down;
  for (uint32_t u = 0; u < uint32_t(n % 5); ++u)
    result += int(u) * 7;
  if (n % 11 == 0)
    result = -result;
  else if (n % 11 == 1)
    result += 1000;
  else
    result += 1;
  return result;
}

int host_search(int n) {
  // Returns from three loops deep.
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) {
      int c = 0;
      while (c < 8) {
        if (a * 64 + b * 8 + c == n % 600)
          return a * 100 + b * 10 + c;
        c += 1;
      }
    }
  return -1;
}

} // namespace

TEST_F(Conformance, NestedControlFlow) {
  Callable<int(int)> search = [](Int n) {
    $for (a, 0, 8) {
      $for (b, 0, 8) {
        Int c = 0;
        $while (c < 8) {
          $if (a * 64 + b * 8 + c == n % 600) { $return(a * 100 + b * 10 + c); };
          c += 1;
        };
      };
    };
    $return(-1);
  };
  Kernel1D kernel = [&](BufferInt out) {
    Int n = cast<int>(dispatch_id().x);
    Int result = 0;
    $for (j, 0, n % 23) {
      $if (j % 3 == 0) { $continue; };
      Bool leave = false;
      $switch (j % 4) {
        $case (0) { result += 1; };
        $case (1) { result += j; };
        $case (2) {
          $if (result > 40) {
            leave = true;
            $break;
          };
          result *= 2;
        };
        $default { result ^= j; };
      };
      $if (leave) { $break; };
      Int k = 0;
      $loop {
        k += 1;
        $if (k > j) { $break; };
        $if (k % 2 == 1) { $continue; };
        result += k;
      };
    };
    $for (down, 10, n % 7, -3) { result -= down; };
    $for (u, range(0u, cast<uint>(n % 5)).unroll(2)) { result += cast<int>(u) * 7; };
    $if (n % 11 == 0) {
      result = -result;
    } $elif (n % 11 == 1) {
      result += 1000;
    } $else {
      result += 1;
    };
    out.write(dispatch_id().x * 2u, result);
    out.write(dispatch_id().x * 2u + 1u, search(n));
  };
  auto shader = device().compile(kernel);
  constexpr int n = 1500;
  auto out = zeros<int>(2 * n);
  stream() << shader(out).dispatch(n) << synchronize();
  std::vector<int> got = download(out);
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(got[2 * i], host_program(i)) << "program on n = " << i;
    ASSERT_EQ(got[2 * i + 1], host_search(i)) << "search on n = " << i;
  }
}

TEST_F(Conformance, EarlyReturnFromKernel) {
  Kernel1D kernel = [](BufferUInt out) {
    UInt i = dispatch_id().x;
    $if (i % 3u == 0u) { $return(); };
    $for (j, 0u, 10u) {
      $if (j == i % 7u) {
        out.write(i, j + 100u);
        $return();
      };
    };
    out.write(i, 7u);
  };
  auto shader = device().compile(kernel);
  constexpr uint32_t n = 300;
  auto out = zeros<uint32_t>(n);
  stream() << shader(out).dispatch(n) << synchronize();
  std::vector<uint32_t> got = download(out);
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t want = i % 3 == 0 ? 0u : i % 7 + 100u;
    ASSERT_EQ(got[i], want) << "thread " << i;
  }
}
