//===- direct.cpp - direct illumination ------------------------------------------===//
//
// Mitsuba's `direct`: `shading_samples` (1), or `emitter_samples` and
// `bsdf_samples` (each defaulting to shading_samples), `hide_emitters`.
// Emitters seen by the camera, plus at the first hit `emitter_samples`
// light samples and `bsdf_samples` BSDF samples combined by the power
// heuristic weighted by the sample counts (Veach's multi-sample MIS).
// Camera rays that miss see the environment (unless emitters are hidden),
// and BSDF samples that escape gather it; scenes without one record no
// code for it.
//
//===----------------------------------------------------------------------===//

#include "monte_carlo.h"

namespace luisa::render {

using namespace luisa::compute;

class DirectIntegrator final : public Integrator {
public:
  DirectIntegrator(SceneLoader &, const Properties &props) : Integrator{props} {
    if (props.has("shading_samples") && (props.has("emitter_samples") || props.has("bsdf_samples")))
      props.error("shading_samples", "give either 'shading_samples' or 'emitter_samples' and "
                                     "'bsdf_samples', not both");
    int64_t shading = props.get_int("shading_samples", 1);
    int64_t emitter = props.get_int("emitter_samples", shading);
    int64_t bsdf = props.get_int("bsdf_samples", shading);
    if (emitter < 0 || bsdf < 0 || emitter + bsdf == 0 || emitter > 1024 || bsdf > 1024)
      props.error("the direct integrator needs 0 to 1024 emitter and BSDF samples, at least one");
    _emitter_samples = static_cast<uint32_t>(emitter);
    _bsdf_samples = static_cast<uint32_t>(bsdf);
    _hide_emitters = props.get_bool("hide_emitters", false);
  }

  void explain(std::vector<std::string> &lines) const override {
    lines.push_back("  " + std::to_string(_emitter_samples) + " emitter and " +
                    std::to_string(_bsdf_samples) + " BSDF samples per pixel sample");
  }

  void sample(const device::DeviceScene &scene, const device::CameraRay &camera_ray,
              device::SamplerState &sampler, std::vector<Float> &out) const override {
    device::SampledWavelengths swl;
    float sum = float(_emitter_samples + _bsdf_samples);
    float frac_light = _emitter_samples / sum, frac_bsdf = _bsdf_samples / sum;
    Float3 result = make_float3(0.f);
    Var<Ray> ray = camera_ray.ray;
    device::SurfaceInteraction it;
    Bool hit = scene.intersect(ray, it);
    if (_hide_emitters) {
      $while (hit & it.is_emitter()) {
        ray = scene.spawn_ray(it, ray.direction);
        hit = scene.intersect(ray, it);
      };
    } else {
      $if (hit & it.is_emitter()) { result += scene.emission(it, swl); };
      if (scene.has_environment()) {
        $if (!hit) { result += scene.environment(normalize(ray.direction), swl); };
      }
    }
    $if (hit & it.has_material()) {
      scene.with_bsdf(it, swl, [&](const device::BSDF &bsdf) {
        Float3 wi = it.wi_local();
        if (bsdf.flags() & bsdf_flags::SMOOTH) {
          $for (i, 0u, _emitter_samples) {
            Float u_select = scene.light_count() > 1 ? sampler.next_1d() : Float{0.f};
            Float2 u = sampler.next_2d();
            device::EmitterSample e = scene.sample_emitter(it, u_select, u, swl);
            $if (e.visible) {
              Float3 wo = it.shading.to_local(e.sample.wo);
              Float3 f = bsdf.evaluate(wi, wo, TransportMode::RADIANCE);
              // A delta light's samples are averaged, not MIS-weighted.
              // (Mitsuba's direct weighs each by 1, which multiplies delta
              // lights by emitter_samples; ours is the unbiased mean.)
              Float mis = Float{1.f / float(_emitter_samples)};
              if (scene.has_non_delta_lights()) {
                Float pdf = bsdf.pdf(wi, wo, TransportMode::RADIANCE);
                mis = ite(e.sample.delta, mis,
                          device::mis_weight(e.sample.pdf * frac_light, pdf * frac_bsdf) * mis);
              }
              result += f * e.sample.L * (mis / e.sample.pdf);
            };
          };
        }
        $for (i, 0u, _bsdf_samples) {
          Float u_lobe = sampler.next_1d();
          Float2 u = sampler.next_2d();
          device::BSDFSample s = bsdf.sample(wi, u_lobe, u, TransportMode::RADIANCE);
          $if (s.pdf > 0.f & any(s.weight != 0.f)) {
            device::SurfaceInteraction light;
            Float3 wo = it.shading.to_world(s.wo);
            Bool found = scene.intersect(scene.spawn_ray(it, wo), light);
            Bool delta = (s.lobe & bsdf_flags::DELTA) != 0u;
            if (scene.has_non_delta_lights()) { // else no hit emits
              $if (found & light.is_emitter()) {
                Float emitter_pdf = ite(delta, 0.f, scene.emitter_pdf(light, it.p));
                result += s.weight * scene.emission(light, swl) *
                          device::mis_weight(s.pdf * frac_bsdf, emitter_pdf * frac_light) *
                          (1.f / float(_bsdf_samples));
              };
            }
            if (scene.has_environment()) {
              $if (!found) {
                Float3 d = normalize(wo);
                Float environment_pdf = 0.f;
                $if (!delta) { environment_pdf = scene.environment_pdf(d); };
                result += s.weight * scene.environment(d, swl) *
                          device::mis_weight(s.pdf * frac_bsdf, environment_pdf * frac_light) *
                          (1.f / float(_bsdf_samples));
              };
            }
          };
        };
      });
    };
    out.emplace_back(result.x);
    out.emplace_back(result.y);
    out.emplace_back(result.z);
  }

private:
  uint32_t _emitter_samples, _bsdf_samples;
  bool _hide_emitters;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(INTEGRATOR, "direct", luisa::render::DirectIntegrator)
