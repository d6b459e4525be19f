//===- SamplerMutationTest.cpp - the chi-square tests catch broken samplers ----===//
//
// A chi-square test that cannot fail proves nothing. `test_mutant`, a BSDF
// plugin of this test binary, wraps a nested BSDF and breaks its sampler
// while leaving evaluate and pdf alone, so that the samples no longer follow
// the pdf the test integrates:
//
// - "warp": the first random number u.x becomes u.x^1.05 (a 5 % distortion
//   of the sampled direction's radius on the disk);
// - "lobe": the lobe-selection number u_lobe becomes u_lobe^1.1 (the
//   probabilities of a plastic's specular and diffuse lobes, of a mask's
//   null lobe, of a blend's two BSDFs drift by up to a tenth);
// - "grazing": for incidence with cos theta_i < 0.01 the sampled direction's
//   z is scaled by 1.1 and renormalized (a sampler off at grazing angles only).
//
// Each chi-square configuration of the material tests (diffuse, plastic,
// roughdiffuse, mask, blendbsdf, principled and principledthin, and of the
// microfacet models roughconductor, roughdielectric and roughplastic the
// whole-sphere ones: GGX and Beckmann, anisotropic, all normals, both sides
// of IORs 1.5 and 3)
// must fail under the mutations that apply to
// it, on the cpu backend (the mutations test the test, not the backends):
// the chi-square test, or the share of smooth-lobe samples against the pdf's
// integral that the material tests check beside it (probe_cache.h).
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include <luisa/render/base/device_scene.h>
#include <luisa/render/base/scene.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace luisa::render {

namespace {

class MutantBSDF final : public device::BSDF {
public:
  MutantBSDF(std::unique_ptr<device::BSDF> nested, std::string mutation)
      : _nested{std::move(nested)}, _mutation{std::move(mutation)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return _nested->flags(); }
  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return _nested->evaluate(wi, wo, mode);
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return _nested->pdf(wi, wo, mode);
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode mode) const override {
    Float2 u2 = u;
    Float ul = u_lobe;
    if (_mutation == "warp")
      u2 = make_float2(pow(u.x, 1.05f), u.y);
    if (_mutation == "lobe")
      ul = pow(u_lobe, 1.1f);
    device::BSDFSample s = _nested->sample(wi, ul, u2, mode);
    if (_mutation == "grazing") {
      Float3 wo = s.wo;
      Float z = wo.z;
      Float3 raised = normalize(make_float3(wo.x, wo.y, z * 1.1f));
      s.wo = ite(abs(wi.z) < 0.01f, raised, s.wo);
    }
    return s;
  }
  Float3 albedo() const override { return _nested->albedo(); }

private:
  std::unique_ptr<device::BSDF> _nested;
  std::string _mutation;
};

class MutantMaterial final : public Material {
public:
  MutantMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    const std::string_view choices[] = {"warp", "lobe", "grazing"};
    _mutation = props.get_choice("mutation", "warp", choices);
    _nested = loader.load<Material>(*props.nodes(NodeKind::BSDF).at(0));
  }
  [[nodiscard]] uint32_t flags() const noexcept override { return _nested->flags(); }
  [[nodiscard]] std::string model() const override {
    return "test_mutant(" + _nested->model() + "," + _mutation + ")";
  }
  void encode(ParameterEncoder &encoder) const override { _nested->encode(encoder); }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    return std::make_unique<MutantBSDF>(_nested->closure(parameters, it, swl, scene), _mutation);
  }

private:
  const Material *_nested = nullptr;
  std::string _mutation;
};

} // namespace

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "test_mutant", luisa::render::MutantMaterial)

namespace {

struct Case {
  const char *name;
  std::string xml;
  std::vector<std::string> mutations;
  std::vector<float> cosines;
};

std::string mutant(const std::string &mutation, const std::string &nested) {
  return R"(<bsdf type="test_mutant"><string name="mutation" value=")" + mutation + R"("/>)" + nested +
         "</bsdf>";
}

} // namespace

TEST(SamplerMutation, EveryChiSquareConfigurationCatchesItsMutations) {
  const std::string plastic =
      R"(<bsdf type="plastic"><float name="int_ior" value="1.5"/><rgb name="diffuse_reflectance" value="0.2, 0.5, 0.8"/></bsdf>)";
  const std::string plastic3 =
      R"(<bsdf type="plastic"><float name="int_ior" value="3"/><rgb name="diffuse_reflectance" value="0.8, 0.5, 0.2"/></bsdf>)";
  const std::string rough_smooth = R"(<bsdf type="roughdiffuse"><float name="alpha" value="0.001"/></bsdf>)";
  const std::string rough = R"(<bsdf type="roughdiffuse"><float name="alpha" value="1"/></bsdf>)";
  const std::string diffuse = R"(<bsdf type="diffuse"/>)";
  const std::string plastic_matched =
      R"(<bsdf type="plastic"><float name="int_ior" value="1.0001"/><float name="ext_ior" value="1"/></bsdf>)";
  const std::string glass = R"(<bsdf type="dielectric"/>)";
  const std::vector<Case> cases = {
      {"plastic 1.5", plastic, {"warp", "lobe"}, {1.f, 0.5f}},
      {"plastic 3", plastic3, {"warp", "lobe"}, {1.f, 0.5f}},
      // At cos 1e-4 a plastic of IOR 1.5 sends 3e-4 of its samples to the
      // diffuse lobe (about 150 here): no test sees their distribution (its
      // chi-square fit passes, weakly; the furnace checks F exactly). With
      // IOR 1.0001 the diffuse lobe keeps 1.4 % there (7,300 samples, too few
      // to see "warp", enough for the others).
      {"plastic 1.0001 grazing", plastic_matched, {"lobe", "grazing"}, {1e-4f}},
      {"roughdiffuse 1e-3", rough_smooth, {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"roughdiffuse 1", rough, {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"mask (diffuse)", R"(<bsdf type="mask"><float name="opacity" value="0.3"/>)" + diffuse + "</bsdf>",
       {"warp", "lobe", "grazing"}, {1.f, 0.5f, 1e-4f}},
      // Both BSDFs sample the cosine: which one is chosen changes nothing
      // (nor does it bias the mixture weight), so "lobe" is no mutation here.
      {"blendbsdf (diffuse, roughdiffuse)",
       R"(<bsdf type="blendbsdf"><float name="weight" value="0.3"/>)" + diffuse + rough + "</bsdf>",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      // Nearly so for plastic and diffuse but at grazing incidence, where
      // the plastic is all specular.
      {"blendbsdf (plastic, diffuse)",
       R"(<bsdf type="blendbsdf"><float name="weight" value="0.6"/>)" + plastic + diffuse + "</bsdf>",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"blendbsdf (plastic, diffuse) grazing",
       R"(<bsdf type="blendbsdf"><float name="weight" value="0.6"/>)" + plastic + diffuse + "</bsdf>",
       {"lobe"}, {1e-4f}},
      {"blendbsdf (dielectric, roughdiffuse)",
       R"(<bsdf type="blendbsdf"><float name="weight" value="0.45"/>)" + glass + rough + "</bsdf>",
       {"warp", "lobe", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"diffuse", diffuse, {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      // The microfacet models of MicrofacetTest, on its whole-sphere grid.
      {"roughconductor ggx 0.1", R"(<bsdf type="roughconductor"><string name="distribution" value="ggx"/>
           <float name="alpha" value="0.1"/></bsdf>)",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"roughconductor beckmann 0.05 x 0.5", R"(<bsdf type="roughconductor"><float name="alpha_u" value="0.05"/>
           <float name="alpha_v" value="0.5"/></bsdf>)",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"roughconductor ggx 1 all normals", R"(<bsdf type="roughconductor"><string name="distribution" value="ggx"/>
           <float name="alpha" value="1"/><boolean name="sample_visible" value="false"/></bsdf>)",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"roughdielectric beckmann 0.1 bk7", R"(<bsdf type="roughdielectric"/>)",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f, -1.f, -0.5f, -1e-4f}},
      // From inside beyond the critical angle (cos 0.745 for bk7, 0.943 for
      // IOR 3) nearly every microfacet reflects totally: which lobe u_lobe
      // picks is decided by F = 1 there, so "lobe" is no mutation.
      {"roughdielectric beckmann 0.1 bk7 (lobe)", R"(<bsdf type="roughdielectric"/>)",
       {"lobe"}, {1.f, 0.5f, 1e-4f, -1.f}},
      {"roughdielectric ggx 0.3 eta 3", R"(<bsdf type="roughdielectric"><string name="distribution" value="ggx"/>
           <float name="alpha" value="0.3"/><float name="int_ior" value="3"/></bsdf>)",
       {"warp"}, {0.8f, 0.1f, -0.9f, -0.3f}},
      {"roughdielectric ggx 0.3 eta 3 (lobe)", R"(<bsdf type="roughdielectric"><string name="distribution" value="ggx"/>
           <float name="alpha" value="0.3"/><float name="int_ior" value="3"/></bsdf>)",
       {"lobe"}, {0.8f, 0.1f, -0.9f}},
      {"roughplastic ggx 0.3 eta 1.9", R"(<bsdf type="roughplastic"><string name="distribution" value="ggx"/>
           <float name="alpha" value="0.3"/><float name="int_ior" value="1.9"/>
           <rgb name="diffuse_reflectance" value="0.1, 0.27, 0.36"/></bsdf>)",
       {"warp", "lobe", "grazing"}, {1.f, 0.5f, 1e-4f}},
      // principled and principledthin (PrincipledTest's whole-sphere grid).
      {"principled default", R"(<bsdf type="principled"/>)", {"warp", "lobe", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"principled anisotropic 1 clearcoat", R"(<bsdf type="principled"><float name="roughness" value="0.4"/>
           <float name="anisotropic" value="1"/><float name="clearcoat" value="1"/>
           <float name="clearcoat_gloss" value="0.5"/><float name="spec_tint" value="0.6"/></bsdf>)",
       {"warp", "lobe", "grazing"}, {1.f, 0.5f, 1e-4f}},
      {"principled glass eta 1.5", R"(<bsdf type="principled"><float name="roughness" value="0.5"/>
           <float name="spec_trans" value="0.9"/><float name="eta" value="1.5"/></bsdf>)",
       {"warp", "grazing"}, {1.f, 0.5f, 1e-4f, -1.f, -1e-4f}},
      // From inside at grazing incidence every facet reflects totally (as
      // for roughdielectric): "lobe" is no mutation there.
      {"principled glass eta 1.5 (lobe)", R"(<bsdf type="principled"><float name="roughness" value="0.5"/>
           <float name="spec_trans" value="0.9"/><float name="eta" value="1.5"/></bsdf>)",
       {"lobe"}, {1.f, 0.5f, 1e-4f, -1.f}},
      {"principledthin anisotropic 1 roughness 1", R"(<bsdf type="principledthin"><float name="roughness" value="1"/>
           <float name="anisotropic" value="1"/><float name="spec_trans" value="0.7"/><float name="sheen" value="0.5"/>
           <float name="flatness" value="0.5"/><float name="diff_trans" value="0.5"/></bsdf>)",
       {"warp", "lobe", "grazing"}, {1.f, 0.5f, 1e-4f, -0.5f, -1e-4f}},
  };
  for (const Case &c : cases)
    for (const std::string &m : c.mutations) {
      BsdfProbe &probe = cached_probe(cpu(), {c.name + std::string(", mutation ") + m, mutant(m, c.xml)});
      for (float cos_theta : c.cosines) {
        if (m == "grazing" && std::abs(cos_theta) >= 0.01f)
          continue; // that mutation does nothing there
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(cos_theta), size_t(1) << 19);
        bool fraction = smooth_fraction_agrees(r, size_t(1) << 19);
        std::printf("[ measured ] %s; smooth fraction %s\n", r.summary.c_str(),
                    fraction ? "as the pdf integrates" : "WRONG");
        EXPECT_FALSE(r.passed && fraction) << "the mutation went unnoticed: " << r.summary;
      }
    }
}
