//===- functions.cpp - callables by value and by reference ----------------===//

#include "conformance.h"

using namespace conformance;

struct Particle {
  float3 position;
  float3 velocity;
  float mass;
  bool alive;
};
LUISA_STRUCT(Particle, position, velocity, mass, alive) {
  [[nodiscard]] auto momentum() const { return velocity * mass; }
};

TEST_F(Conformance, CallablesByValueAndByReference) {
  // By value: the callee's changes to its parameter stay in the callee.
  Callable twice = [](Float x) {
    x = x * 2.f;
    return x;
  };
  // By reference: the caller sees the callee's stores.
  Callable accumulate = [](Float &sum, Int &count, Float x) {
    sum += x;
    count += 1;
  };
  Callable<float(float)> clamp01 = [](Float x) {
    $if (x < 0.f) { $return(0.f); };
    $return(min(x, 1.f));
  };
  // Structs by value and by reference, and a callable calling callables.
  Callable step = [&](Var<Particle> &p, Float dt) {
    p.position += p.velocity * dt;
    $if (p.position.y < 0.f) { p.alive = false; };
    Float speed = length(p.velocity);
    p.mass = clamp01(speed) + twice(p.mass);
  };
  Kernel1D kernel = [&](BufferFloat in, BufferFloat out, BufferVar<Particle> ps) {
    UInt i = dispatch_id().x;
    Float x = in.read(i);
    Float y = twice(x);
    Float sum = 0.f;
    Int count = 0;
    $for (k, 0, 4) { accumulate(sum, count, x + cast<float>(k)); };
    out.write(i * 4u, x);
    out.write(i * 4u + 1u, y);
    out.write(i * 4u + 2u, sum + cast<float>(count));
    out.write(i * 4u + 3u, clamp01(x));
    Var<Particle> p = ps.read(i);
    step(p, 0.5f);
    ps.write(i, p);
  };
  auto shader = device().compile(kernel);
  constexpr uint32_t n = 200;
  std::vector<float> xs(n);
  std::vector<Particle> particles(n);
  for (uint32_t i = 0; i < n; ++i) {
    xs[i] = float(i) * 0.01f - 0.5f;
    particles[i] = Particle{{float(i), 1.f - float(i) * 0.02f, 0.f},
                            {0.1f, -float(i) * 0.01f, 0.5f},
                            float(i) * 0.1f,
                            true};
  }
  auto in = upload(xs);
  auto out = zeros<float>(n * 4);
  auto ps = upload(particles);
  stream() << shader(in, out, ps).dispatch(n) << synchronize();
  std::vector<float> got = download(out);
  std::vector<Particle> gp = download(ps);
  for (uint32_t i = 0; i < n; ++i) {
    float x = xs[i];
    float sum = 0.f;
    for (int k = 0; k < 4; ++k)
      sum += x + float(k);
    float want[4] = {x, x * 2.f, sum + 4.f, std::fmin(std::fmax(x, 0.f), 1.f)};
    if (x < 0.f)
      want[3] = 0.f;
    for (int k = 0; k < 4; ++k)
      ASSERT_TRUE(same_float(got[i * 4 + k], want[k]))
          << "result " << k << " of thread " << i;
    Particle p = particles[i];
    for (int c = 0; c < 3; ++c)
      p.position[c] += p.velocity[c] * 0.5f;
    if (p.position.y < 0.f)
      p.alive = false;
    float speed = std::sqrt((p.velocity.x * p.velocity.x +
                             p.velocity.y * p.velocity.y) +
                            p.velocity.z * p.velocity.z);
    p.mass = (speed < 0.f ? 0.f : std::fmin(speed, 1.f)) + p.mass * 2.f;
    for (int c = 0; c < 3; ++c)
      ASSERT_TRUE(same_float(gp[i].position[c], p.position[c])) << "particle " << i;
    ASSERT_EQ(gp[i].alive, p.alive) << "particle " << i;
    ASSERT_TRUE(same_float(gp[i].mass, p.mass)) << "particle " << i;
  }
}
