//===- statistics.cpp - comparing renders with references -------------------===//

#include "statistics.h"

#include <luisa/render/image_io.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

namespace luisa::render::test {

namespace {

double3 rgb_to_xyz(double r, double g, double b) {
  return {0.412453 * r + 0.357580 * g + 0.180423 * b, 0.212671 * r + 0.715160 * g + 0.072169 * b,
          0.019334 * r + 0.119193 * g + 0.950227 * b};
}

double p_value(double z) { return std::erfc(std::abs(z) / std::sqrt(2.0)); }

void check(const ImageStats &a, const ImageStats &b) {
  if (a.size.x != b.size.x || a.size.y != b.size.y || a.mean.size() != b.mean.size())
    throw std::invalid_argument("the images differ in size");
}

PixelTest finish(PixelTest t, size_t pixels) {
  t.pass_fraction = t.tested ? double(t.tested - t.failed) / double(t.tested) : 1.0;
  // Mitsuba: count(success) / 3 >= 0.9975 * pixel_count.
  t.passed = double(t.tested - t.failed) / 3.0 >= 0.9975 * double(pixels);
  return t;
}

} // namespace

std::string PixelTest::summary() const {
  char s[200];
  std::snprintf(s, sizeof s, "%zu of %zu pixel channels pass (%.4f), min p %.3g, alpha %.3g: %s",
                tested - failed, tested, pass_fraction, min_p, alpha, passed ? "passed" : "FAILED");
  std::string text = s;
  if (!passed) {
    std::snprintf(s, sizeof s, " (worst: pixel %zu channel %d, %.6g vs %.6g)", worst_pixel,
                  worst_channel, worst_a, worst_b);
    text += s;
  }
  return text;
}

std::string MeanTest::summary() const {
  char s[200];
  std::snprintf(s, sizeof s, "image mean ratio %.4f %.4f %.4f, z %.2f %.2f %.2f: %s", ratio[0],
                ratio[1], ratio[2], z[0], z[1], z[2], passed ? "passed" : "FAILED");
  return s;
}

std::string Power::summary() const {
  auto text = [](double b) {
    char s[32];
    if (b <= 0.0)
      return std::string("none up to 100%");
    std::snprintf(s, sizeof s, "%.2f%%", b * 100.0);
    return std::string(s);
  };
  return "smallest bias caught: uniform " + text(uniform) + ", structured " + text(structured);
}

PixelTest mitsuba_pixel_test(const ImageStats &ours, const ImageStats &reference) {
  check(ours, reference);
  size_t n = ours.mean.size();
  PixelTest t;
  t.alpha = 1.0 - std::pow(1.0 - 0.01, 1.0 / double(n));
  for (size_t i = 0; i < n; ++i) {
    const float4 &a = ours.mean[i], &r = reference.mean[i], &v = reference.variance[i];
    double3 xa = rgb_to_xyz(a.x, a.y, a.z), xr = rgb_to_xyz(r.x, r.y, r.z);
    // Mitsuba stores the XYZ variance mapped back through the inverse
    // matrix; the forward matrix recovers it.
    double3 xv = rgb_to_xyz(v.x, v.y, v.z);
    for (int c = 0; c < 3; ++c) {
      double variance = std::max(xv[c], 1e-4);
      double z = std::abs(xa[c] - xr[c]) * std::sqrt(double(ours.spp) / variance);
      double p = p_value(z);
      if (p < t.min_p) {
        t.min_p = p;
        t.worst_pixel = i, t.worst_channel = c, t.worst_a = xa[c], t.worst_b = xr[c];
      }
      ++t.tested;
      t.failed += !(p > t.alpha);
    }
  }
  return finish(t, n);
}

PixelTest two_sample_pixel_test(const ImageStats &a, const ImageStats &b,
                                const std::vector<bool> *pixels) {
  check(a, b);
  size_t n = a.mean.size(), tested_pixels = 0;
  for (size_t i = 0; i < n; ++i)
    tested_pixels += !pixels || (*pixels)[i];
  PixelTest t;
  t.alpha = 1.0 - std::pow(1.0 - 0.01, 1.0 / double(std::max<size_t>(tested_pixels, 1)));
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      if (pixels && !(*pixels)[i])
        continue;
      // The larger of the two per-sample variances for both: a noisy
      // estimate of a rare event can have seen none (variance 0) while the
      // other has, and the two estimators may differ in variance.
      double v = std::max(a.variance[i][c], b.spp ? b.variance[i][c] : 0.f);
      double variance = v / a.spp + (b.spp ? v / b.spp : 0.0);
      double difference = double(a.mean[i][c]) - b.mean[i][c];
      ++t.tested;
      if (!(variance > 0.0)) {
        // Noise-free pixels (the background) must agree exactly.
        t.failed += difference != 0.0;
        continue;
      }
      double p = p_value(difference / std::sqrt(variance));
      if (p < t.min_p) {
        t.min_p = p;
        t.worst_pixel = i, t.worst_channel = c, t.worst_a = a.mean[i][c], t.worst_b = b.mean[i][c];
      }
      t.failed += !(p > t.alpha);
    }
  return finish(t, tested_pixels);
}

MeanTest image_mean_test(const ImageStats &a, const ImageStats &b) {
  check(a, b);
  MeanTest t;
  size_t n = a.mean.size();
  for (int c = 0; c < 3; ++c) {
    double sa = 0.0, sb = 0.0, variance = 0.0;
    for (size_t i = 0; i < n; ++i) {
      sa += a.mean[i][c];
      sb += b.mean[i][c];
      // With an exact reference, its own variance stands for ours.
      double va = a.spp ? (a.variance.empty() ? b.variance[i][c] : a.variance[i][c]) / a.spp : 0.0;
      double vb = b.spp ? b.variance[i][c] / b.spp : 0.0;
      if (!a.spp && !b.spp)
        va = 0.0;
      variance += va + vb;
    }
    t.ratio[c] = sb != 0.0 ? sa / sb : (sa == 0.0 ? 1.0 : INFINITY);
    t.z[c] = variance > 0.0 ? (sa - sb) / std::sqrt(variance) : (sa == sb ? 0.0 : INFINITY);
    t.passed &= std::abs(t.z[c]) < 4.0;
  }
  return t;
}

Power measure_power(const ImageStats &a, const ImageStats &b,
                    const std::function<bool(const ImageStats &, const ImageStats &)> &passes) {
  // Only noisy pixels are biased: noise-free ones (an emitter seen
  // directly) would make any bias detectable and the figure meaningless.
  auto noisy = [&](size_t i) {
    for (const std::vector<float4> *variance : {&a.variance, &b.variance})
      if (!variance->empty()) {
        const float4 &v = (*variance)[i];
        if (!(v.x > 1e-4f && v.y > 1e-4f && v.z > 1e-4f))
          return false;
      }
    return true;
  };
  auto biased = [&](double bias, bool structured) {
    ImageStats c = a;
    for (uint32_t y = 0; y < a.size.y; ++y)
      for (uint32_t x = 0; x < a.size.x; ++x) {
        if (!noisy(size_t(y) * a.size.x + x))
          continue;
        double sign = structured && (((x / 4) + (y / 4)) % 2) ? -1.0 : 1.0;
        float scale = static_cast<float>(1.0 + sign * bias);
        float4 &m = c.mean[size_t(y) * a.size.x + x];
        m = float4{m.x * scale, m.y * scale, m.z * scale, m.w};
      }
    return c;
  };
  auto smallest = [&](bool structured) {
    if (passes(biased(1.0, structured), b))
      return 0.0;
    double lo = 1e-4, hi = 1.0;
    if (!passes(biased(lo, structured), b))
      return lo;
    for (int i = 0; i < 30; ++i) {
      double mid = std::sqrt(lo * hi);
      (passes(biased(mid, structured), b) ? lo : hi) = mid;
    }
    return hi;
  };
  return Power{smallest(false), smallest(true)};
}

ImageStats load_stats(const std::string &mean_file, const std::string &variance_file, uint32_t spp) {
  ImageData mean = load_image(mean_file);
  ImageStats s;
  s.size = mean.size;
  s.spp = spp;
  size_t n = size_t(mean.size.x) * mean.size.y;
  int r = mean.channel("R"), g = mean.channel("G"), b = mean.channel("B");
  if (r < 0 || g < 0 || b < 0)
    throw std::runtime_error(mean_file + ": no R, G, B channels");
  s.mean.resize(n);
  size_t c = mean.channel_count();
  for (size_t i = 0; i < n; ++i)
    s.mean[i] = float4{mean.pixels[i * c + r], mean.pixels[i * c + g], mean.pixels[i * c + b], 1.f};
  const ImageData *source = &mean;
  ImageData variance;
  int vr = mean.channel("variance.R"), vg = mean.channel("variance.G"), vb = mean.channel("variance.B");
  if (!variance_file.empty()) {
    variance = load_image(variance_file);
    if (variance.size.x != mean.size.x || variance.size.y != mean.size.y)
      throw std::runtime_error(variance_file + ": its size differs from " + mean_file);
    source = &variance;
    vr = variance.channel("R"), vg = variance.channel("G"), vb = variance.channel("B");
  }
  if (vr < 0 || vg < 0 || vb < 0)
    throw std::runtime_error(mean_file + ": no variance channels");
  size_t vc = source->channel_count();
  s.variance.resize(n);
  for (size_t i = 0; i < n; ++i)
    s.variance[i] = float4{source->pixels[i * vc + vr], source->pixels[i * vc + vg],
                           source->pixels[i * vc + vb], 0.f};
  return s;
}

PooledStatistic pooled_statistic(const std::vector<double> &observed, const std::vector<double> &expected) {
  std::vector<size_t> order(expected.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
  PooledStatistic r;
  double pooled_observed = 0.0, pooled_expected = 0.0;
  for (size_t i : order) {
    if (expected[i] == 0.0 && observed[i] != 0.0)
      r.impossible = true;
    if (expected[i] >= 5.0) {
      double d = observed[i] - expected[i];
      r.statistic += d * d / expected[i];
      ++r.dof;
    } else if (observed[i] != 0.0 || expected[i] != 0.0) {
      pooled_observed += observed[i];
      pooled_expected += expected[i];
      if (pooled_expected > 5.0) {
        double d = pooled_observed - pooled_expected;
        r.statistic += d * d / pooled_expected;
        pooled_observed = pooled_expected = 0.0;
        ++r.dof;
      }
    }
  }
  --r.dof;
  return r;
}

} // namespace luisa::render::test
