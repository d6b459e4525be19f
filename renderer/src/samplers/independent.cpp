//===- independent.cpp - uniform random samples -------------------------------===//
//
// Mitsuba's `independent`: `sample_count` (4), `seed` (0). Every dimension
// is an independent uniform number from a PCG seeded by hashing the pixel,
// the sample index and the seed.
//
//===----------------------------------------------------------------------===//

#include "pcg.h"

#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

class IndependentSampler final : public Sampler {
public:
  using Sampler::Sampler;
  std::unique_ptr<device::SamplerState> start(Expr<uint2> pixel, Expr<uint> index) const override {
    UInt seed = device::hash_combine(pixel.x, device::hash_combine(pixel.y, index ^ device::pcg_hash(this->seed())));
    return std::make_unique<device::PcgState>(seed);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SAMPLER, "independent", luisa::render::IndependentSampler)
