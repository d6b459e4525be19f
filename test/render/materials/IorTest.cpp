//===- IorTest.cpp - named IORs and named conductors ----------------------------===//
//
// Mitsuba's table of named dielectric IORs; the named conductors' RGB eta
// and k, computed from the measured spectra of the shared data
// (../shared/data/mitsuba/ior) and compared with what Mitsuba 3.9.1's
// scalar_rgb variant makes of the same files (mi.traverse of a `conductor`
// with that `material`; skipped where the data is absent); a conductor's
// sampled weight against the complex Fresnel equations written out here;
// and the errors for unknown names and missing data.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include "../../../renderer/src/materials/ior.h"

#include <gtest/gtest.h>

#include <complex>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

/// The unpolarized reflectance of a conductor with IOR n = eta + i k.
double conductor_fresnel_reference(double cos_i, double eta, double k) {
  std::complex<double> n{eta, k};
  double sin2 = 1.0 - cos_i * cos_i;
  std::complex<double> root = std::sqrt(n * n - sin2);
  std::complex<double> rs = (cos_i - root) / (cos_i + root);
  std::complex<double> rp = (n * n * cos_i - root) / (n * n * cos_i + root);
  return 0.5 * (std::norm(rs) + std::norm(rp));
}

bool ior_data_present() {
  for (const std::filesystem::path &dir : ior_data_directories())
    if (std::filesystem::exists(dir / "Au.eta.spd"))
      return true;
  return false;
}

std::string load_error(const std::string &bsdf) {
  try {
    auto scene = scene_from(R"(<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">
        <integer name="width" value="1"/><integer name="height" value="1"/></film></sensor>
        <shape type="rectangle">)" + bsdf +
                            "</shape></scene>");
  } catch (const SceneError &e) {
    return e.what();
  }
  return "";
}

/// Sets LUISA_IOR_DIR for one scope.
class ScopedIorDir {
public:
  explicit ScopedIorDir(const std::string &dir) {
    if (const char *old = std::getenv("LUISA_IOR_DIR"))
      _old = old;
    ::setenv("LUISA_IOR_DIR", dir.c_str(), 1);
  }
  ~ScopedIorDir() {
    if (_old)
      ::setenv("LUISA_IOR_DIR", _old->c_str(), 1);
    else
      ::unsetenv("LUISA_IOR_DIR");
  }

private:
  std::optional<std::string> _old;
};

struct MitsubaConductor {
  const char *name;
  double3 eta, k;
};
// Mitsuba 3.9.1, scalar_rgb: mi.traverse(mi.load_dict({'type': 'conductor',
// 'material': name}))['eta.value'] and ['k.value'].
const MitsubaConductor mitsuba_conductors[] = {
    {"Au", {0.143036, 0.375307, 1.44205}, {3.983, 2.38556, 1.60336}},
    {"Cu", {0.201005, 0.92375, 1.10222}, {3.91326, 2.45305, 2.14209}},
    {"Al", {1.6575, 0.880405, 0.521244}, {9.22381, 6.2695, 4.837}},
    {"Ag", {0.155276, 0.116728, 0.138388}, {4.82835, 3.12222, 2.1469}},
    {"Cu_palik", {0.213229, 0.919715, 1.10241}, {3.92187, 2.45733, 2.13658}},
    {"W", {4.37082, 3.30025, 2.99841}, {3.50064, 2.60487, 2.27323}},
};

} // namespace

TEST(NamedIor, TableIsMitsubas) {
  const std::pair<const char *, double> table[] = {
      {"vacuum", 1.0},          {"helium", 1.000036},      {"hydrogen", 1.000132},
      {"air", 1.000277},        {"carbon dioxide", 1.00045}, {"water", 1.3330},
      {"acetone", 1.36},        {"ethanol", 1.361},        {"carbon tetrachloride", 1.461},
      {"glycerol", 1.4729},     {"benzene", 1.501},        {"silicone oil", 1.52045},
      {"bromine", 1.661},       {"water ice", 1.31},       {"fused quartz", 1.458},
      {"pyrex", 1.470},         {"acrylic glass", 1.49},   {"polypropylene", 1.49},
      {"bk7", 1.5046},          {"sodium chloride", 1.544}, {"amber", 1.55},
      {"pet", 1.5750},          {"diamond", 2.419}};
  for (const auto &[name, value] : table) {
    std::optional<double> v = named_ior(name);
    ASSERT_TRUE(v.has_value()) << name;
    EXPECT_EQ(*v, value) << name;
  }
  EXPECT_EQ(named_ior("BK7").value_or(0.0), 1.5046) << "names are case-insensitive, as in Mitsuba";
  EXPECT_EQ(named_ior("Fused Quartz").value_or(0.0), 1.458);
  EXPECT_FALSE(named_ior("glass").has_value());
  EXPECT_FALSE(named_ior("").has_value());
}

TEST(NamedConductor, ColoursMatchMitsuba) {
  if (!ior_data_present())
    GTEST_SKIP() << "the measured IOR data (../shared/data/mitsuba/ior) is absent";
  for (const MitsubaConductor &m : mitsuba_conductors) {
    ConductorColors c = conductor_ior_colors(m.name);
    for (int i = 0; i < 3; ++i) {
      // Mitsuba samples the CIE tables slightly differently (and in float).
      EXPECT_NEAR(c.eta[i], m.eta[i], 3e-3 * m.eta[i] + 1e-4) << m.name << " eta, channel " << i;
      EXPECT_NEAR(c.k[i], m.k[i], 3e-3 * m.k[i] + 1e-4) << m.name << " k, channel " << i;
    }
  }
}

TEST(NamedConductor, EveryMitsubaMaterialLoads) {
  if (!ior_data_present())
    GTEST_SKIP() << "the measured IOR data (../shared/data/mitsuba/ior) is absent";
  for (std::string_view name : conductor_material_names()) {
    if (name == "none")
      continue;
    std::string bsdf = R"(<bsdf type="conductor"><string name="material" value=")" +
                       std::string(name) + R"("/></bsdf>)";
    EXPECT_EQ(load_error(bsdf), "") << name;
    ConductorColors c = conductor_ior_colors(name);
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(std::isfinite(c.eta[i]) && c.eta[i] >= 0.0) << name;
      EXPECT_TRUE(std::isfinite(c.k[i]) && c.k[i] >= 0.0) << name;
    }
  }
}

TEST(NamedConductor, SampledWeightIsTheComplexFresnelReflectance) {
  if (!ior_data_present())
    GTEST_SKIP() << "the measured IOR data (../shared/data/mitsuba/ior) is absent";
  ConductorColors gold = conductor_ior_colors("Au");
  for (Device *device : devices()) {
    BsdfProbe &probe = cached_probe(*device, {"conductor Au", R"(<bsdf type="conductor"><string name="material" value="Au"/>
        <rgb name="specular_reflectance" value="0.9, 1, 0.8"/></bsdf>)"});
    const double factor[3] = {0.9, 1.0, 0.8};
    std::vector<float3> wi;
    for (float c : {1.f, 0.7f, 0.3f, 1e-2f, 1e-4f})
      wi.push_back(direction_from_cos_theta(c));
    std::vector<BsdfProbe::Sample> s =
        probe.sample(wi, std::vector<float>(wi.size(), 0.5f),
                     std::vector<float2>(wi.size(), float2{0.5f, 0.5f}));
    for (size_t i = 0; i < wi.size(); ++i) {
      EXPECT_EQ(s[i].lobe, bsdf_flags::DELTA_REFLECTION);
      EXPECT_EQ(s[i].pdf, 1.f);
      EXPECT_NEAR(s[i].wo.z, wi[i].z, 1e-7);
      for (int c = 0; c < 3; ++c) {
        double expected = factor[c] * conductor_fresnel_reference(wi[i].z, gold.eta[c], gold.k[c]);
        EXPECT_NEAR(s[i].weight[c], expected, 2e-5 + 1e-4 * expected)
            << "Au at cos " << wi[i].z << ", channel " << c << " on " << device->backend_name();
      }
    }
    // At normal incidence against Mitsuba's eta and k directly.
    const MitsubaConductor &m = mitsuba_conductors[0];
    for (int c = 0; c < 3; ++c) {
      double F = ((m.eta[c] - 1) * (m.eta[c] - 1) + m.k[c] * m.k[c]) /
                 ((m.eta[c] + 1) * (m.eta[c] + 1) + m.k[c] * m.k[c]);
      EXPECT_NEAR(s[0].weight[c], factor[c] * F, 2e-3) << "channel " << c;
    }
    // Back-facing: black, as in Mitsuba.
    std::vector<BsdfProbe::Sample> below = probe.sample({direction_from_cos_theta(-0.5f)}, {0.5f},
                                                        {float2{0.5f, 0.5f}});
    EXPECT_EQ(below[0].pdf, 0.f);
    EXPECT_EQ(below[0].weight.y, 0.f);
  }
}

TEST(NamedConductor, EtaAndKGivenDirectly) {
  // Mitsuba's defaults where only one of them is given: eta 0, k 1.
  BsdfProbe &probe = cached_probe(cpu(), {"conductor k only", R"(<bsdf type="conductor"><float name="k" value="2"/></bsdf>)"});
  std::vector<BsdfProbe::Sample> s =
      probe.sample({direction_from_cos_theta(0.6f)}, {0.5f}, {float2{0.5f, 0.5f}});
  EXPECT_NEAR(s[0].weight.x, conductor_fresnel_reference(0.6, 0.0, 2.0), 1e-5);
  BsdfProbe &spectra = cached_probe(cpu(), {"conductor spectra", R"(<bsdf type="conductor">
      <spectrum name="eta" value="0.789"/><spectrum name="k" value="6.15"/></bsdf>)"});
  s = spectra.sample({direction_from_cos_theta(0.6f)}, {0.5f}, {float2{0.5f, 0.5f}});
  EXPECT_NEAR(s[0].weight.z, conductor_fresnel_reference(0.6, 0.789, 6.15), 1e-5);
}

TEST(NamedConductor, ErrorsNameTheMaterialThePlacesAndTheChoices) {
  std::string both = load_error(R"(<bsdf type="conductor"><string name="material" value="Au"/>
                                    <rgb name="eta" value="0.2"/></bsdf>)");
  EXPECT_NE(both.find("not both"), std::string::npos) << both;
  std::string unknown = load_error(R"(<bsdf type="conductor"><string name="material" value="Unobtainium"/></bsdf>)");
  EXPECT_NE(unknown.find("Unobtainium"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("Cu_palik"), std::string::npos) << "the message lists the names: " << unknown;
  // With LUISA_IOR_DIR pointing at an empty directory the data is absent.
  std::filesystem::path empty =
      std::filesystem::temp_directory_path() / ("luisa-no-ior-" + std::to_string(::getpid()));
  std::filesystem::create_directories(empty);
  {
    ScopedIorDir scoped{empty.string()};
    std::string absent = load_error(R"(<bsdf type="conductor"><string name="material" value="Au"/></bsdf>)");
    EXPECT_NE(absent.find("'Au'"), std::string::npos) << absent;
    EXPECT_NE(absent.find(empty.string()), std::string::npos) << "names the place looked: " << absent;
    EXPECT_NE(absent.find("LUISA_IOR_DIR"), std::string::npos) << absent;
    EXPECT_NE(absent.find("Ag, Al"), std::string::npos) << "lists the valid names: " << absent;
    EXPECT_NE(absent.find("test.xml:"), std::string::npos) << "at the property: " << absent;
    // "none" needs no data.
    EXPECT_EQ(load_error(R"(<bsdf type="conductor"><string name="material" value="none"/></bsdf>)"), "");
  }
  std::filesystem::remove_all(empty);
}
