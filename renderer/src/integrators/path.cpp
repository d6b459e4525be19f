//===- path.cpp - unidirectional path tracing ----------------------------------===//
//
// Mitsuba's `path`: `max_depth` (-1), `rr_depth` (5), `hide_emitters`
// (false). Next-event estimation at every vertex whose BSDF has a smooth
// lobe, combined with BSDF sampling by the power heuristic; Russian
// roulette with survival min(max(throughput) eta^2, 0.95) from rr_depth on.
// The same estimator as Mitsuba's path.cpp, so that renders compare. Rays
// that leave the scene see the environment (if the scene has one: else no
// code for it), MIS-weighted as hits on emitters are; hide_emitters hides
// it from camera rays, as Mitsuba's does.
//
//===----------------------------------------------------------------------===//

#include "monte_carlo.h"

namespace luisa::render {

using namespace luisa::compute;

class PathIntegrator final : public MonteCarloIntegrator {
public:
  using MonteCarloIntegrator::MonteCarloIntegrator;

  void sample(const device::DeviceScene &scene, const device::CameraRay &camera_ray,
              device::SamplerState &sampler, std::vector<Float> &out) const override {
    device::SampledWavelengths swl;
    Float3 result = make_float3(0.f);
    if (max_depth() != 0) {
      Var<Ray> ray = camera_ray.ray;
      Float3 throughput = make_float3(1.f);
      Float eta = 1.f;
      UInt depth = 0u;
      Float3 previous_p;
      Float previous_pdf = 1.f;
      Bool previous_delta = true;
      device::SurfaceInteraction it;
      Bool hit = scene.intersect(ray, it);
      if (hide_emitters()) {
        // Camera rays pass through emitters (Mitsuba's skip_area_emitters).
        $while (hit & it.is_emitter()) {
          ray = scene.spawn_ray(it, ray.direction);
          hit = scene.intersect(ray, it);
        };
      }
      $loop {
        $if (!hit) {
          if (scene.has_environment()) {
            // Camera rays see the environment unless emitters are hidden.
            Bool visible = hide_emitters() ? Bool{depth > 0u} : Bool{true};
            $if (visible) {
              Float3 wo = normalize(ray.direction);
              Float environment_pdf = 0.f;
              $if (!previous_delta) { environment_pdf = scene.environment_pdf(wo); };
              result += throughput * scene.environment(wo, swl) *
                        device::mis_weight(previous_pdf, environment_pdf);
            };
          }
          $break;
        };
        // Only non-delta emitters can be hit: where every light is delta
        // (point, spot, directional, projector, directionalarea) no hit
        // emits and no MIS code is recorded.
        if (scene.has_non_delta_lights()) {
          $if (it.is_emitter()) {
            Float emitter_pdf = 0.f;
            $if (!previous_delta) { emitter_pdf = scene.emitter_pdf(it, previous_p); };
            Float3 L = scene.emission(it, swl);
            result += throughput * L * device::mis_weight(previous_pdf, emitter_pdf);
          };
        }
        if (max_depth() > 0) {
          $if (depth + 1u >= static_cast<uint32_t>(max_depth())) { $break; };
        }
        $if (!it.has_material()) { $break; };
        // Next-event estimation (its BSDF terms are evaluated below).
        device::EmitterSample emitter;
        Float u_select = scene.light_count() > 1 ? sampler.next_1d() : Float{0.f};
        Float2 u_light = sampler.next_2d();
        emitter = scene.sample_emitter(it, u_select, u_light, swl);
        Float u_lobe = sampler.next_1d();
        Float2 u_bsdf = sampler.next_2d();
        Float3 wo_world;
        Float3 weight;
        Float pdf;
        Float sampled_eta;
        Bool delta;
        scene.with_bsdf(it, swl, [&](const device::BSDF &bsdf) {
          Float3 wi = it.wi_local();
          if (bsdf.flags() & bsdf_flags::SMOOTH) {
            $if (emitter.visible) {
              Float3 wo = it.shading.to_local(emitter.sample.wo);
              Float3 f = bsdf.evaluate(wi, wo, TransportMode::RADIANCE);
              Float mis = 1.f;
              if (scene.has_non_delta_lights()) {
                Float bsdf_pdf = bsdf.pdf(wi, wo, TransportMode::RADIANCE);
                mis = ite(emitter.sample.delta, 1.f, device::mis_weight(emitter.sample.pdf, bsdf_pdf));
              }
              result += throughput * f * emitter.sample.L * (mis / emitter.sample.pdf);
            };
          }
          device::BSDFSample s = bsdf.sample(wi, u_lobe, u_bsdf, TransportMode::RADIANCE);
          wo_world = it.shading.to_world(s.wo);
          weight = s.weight;
          pdf = s.pdf;
          sampled_eta = s.eta;
          delta = (s.lobe & bsdf_flags::DELTA) != 0u;
        });
        $if (!(pdf > 0.f)) { $break; };
        throughput *= weight;
        eta *= sampled_eta;
        previous_p = it.p;
        previous_pdf = pdf;
        previous_delta = delta;
        depth += 1u;
        Float throughput_max = reduce_max(throughput);
        $if (!(throughput_max > 0.f)) { $break; };
        $if (depth >= rr_depth()) {
          Float q = min(throughput_max * eta * eta, 0.95f);
          $if (sampler.next_1d() >= q) { $break; };
          throughput *= 1.f / q;
        };
        ray = scene.spawn_ray(it, wo_world);
        hit = scene.intersect(ray, it);
      };
    }
    out.emplace_back(result.x);
    out.emplace_back(result.y);
    out.emplace_back(result.z);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(INTEGRATOR, "path", luisa::render::PathIntegrator)
