//===- aov.cpp - arbitrary output variables ---------------------------------------===//
//
// Mitsuba's `aov`: `aovs` = "name:type, ..." with the types `albedo`,
// `depth`, `position`, `uv`, `geo_normal`, `sh_normal`, `prim_index` and
// `shape_index`, of the first surface the camera ray hits (zero where it
// hits nothing); nested integrators' channels come first. Channels are
// "<name>" for scalars, "<name>.U/V" for UVs, "<name>.X/Y/Z" for positions
// and normals and "<name>.R/G/B" for albedo.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/integrator.h"
#include "luisa/render/base/scene.h"

#include <sstream>

namespace luisa::render {

using namespace luisa::compute;

class AovIntegrator final : public Integrator {
public:
  enum class Kind { ALBEDO, DEPTH, POSITION, UV, GEO_NORMAL, SH_NORMAL, PRIM_INDEX, SHAPE_INDEX };

  AovIntegrator(SceneLoader &loader, const Properties &props) : Integrator{props} {
    static const std::pair<std::string_view, Kind> kinds[] = {
        {"albedo", Kind::ALBEDO},         {"depth", Kind::DEPTH},
        {"position", Kind::POSITION},     {"uv", Kind::UV},
        {"geo_normal", Kind::GEO_NORMAL}, {"sh_normal", Kind::SH_NORMAL},
        {"prim_index", Kind::PRIM_INDEX}, {"shape_index", Kind::SHAPE_INDEX}};
    std::string list = props.get_string("aovs");
    std::istringstream in{list};
    std::string item;
    while (std::getline(in, item, ',')) {
      auto trim = [](std::string s) {
        size_t a = s.find_first_not_of(" \t\n"), b = s.find_last_not_of(" \t\n");
        return a == std::string::npos ? std::string{} : s.substr(a, b - a + 1);
      };
      item = trim(item);
      size_t colon = item.find(':');
      if (colon == std::string::npos || colon == 0)
        props.error("aovs", "aov '" + item + "' is not 'name:type'");
      std::string name = trim(item.substr(0, colon)), type = trim(item.substr(colon + 1));
      auto it = std::find_if(std::begin(kinds), std::end(kinds),
                             [&](const auto &k) { return k.first == type; });
      if (it == std::end(kinds))
        props.error("aovs", "unknown aov type '" + type + "'; valid: albedo, depth, position, uv, "
                            "geo_normal, sh_normal, prim_index, shape_index");
      _aovs.emplace_back(name, it->second);
    }
    if (_aovs.empty())
      props.error("aovs", "the aov integrator needs at least one aov");
    for (const NodeDesc *desc : props.nodes(NodeKind::INTEGRATOR))
      _nested.push_back(loader.load<Integrator>(*desc));
  }

  [[nodiscard]] std::vector<std::string> channels() const override {
    std::vector<std::string> names;
    for (const Integrator *nested : _nested)
      for (const std::string &c : nested->channels())
        names.push_back(c);
    for (const auto &[name, kind] : _aovs) {
      switch (kind) {
      case Kind::DEPTH:
      case Kind::PRIM_INDEX:
      case Kind::SHAPE_INDEX: names.push_back(name); break;
      case Kind::UV:
        names.push_back(name + ".U");
        names.push_back(name + ".V");
        break;
      case Kind::ALBEDO:
        for (const char *c : {".R", ".G", ".B"})
          names.push_back(name + c);
        break;
      default:
        for (const char *c : {".X", ".Y", ".Z"})
          names.push_back(name + c);
      }
    }
    return names;
  }
  bool set_max_depth(uint32_t depth) override {
    bool any = false;
    for (Integrator *nested : _nested)
      any |= nested->set_max_depth(depth);
    return any;
  }

  void sample(const device::DeviceScene &scene, const device::CameraRay &ray,
              device::SamplerState &sampler, std::vector<Float> &out) const override {
    for (const Integrator *nested : _nested)
      nested->sample(scene, ray, sampler, out);
    device::SampledWavelengths swl;
    device::SurfaceInteraction it;
    Bool hit = scene.intersect(ray.ray, it);
    for (const auto &[name, kind] : _aovs) {
      auto put = [&](Expr<float> v) { out.emplace_back(ite(hit, v, 0.f)); };
      switch (kind) {
      case Kind::DEPTH: put(it.t * length(ray.ray.direction)); break;
      case Kind::PRIM_INDEX: put(cast<float>(it.primitive)); break;
      case Kind::SHAPE_INDEX: put(cast<float>(it.instance)); break;
      case Kind::UV:
        put(it.uv.x);
        put(it.uv.y);
        break;
      case Kind::POSITION:
        put(it.p.x);
        put(it.p.y);
        put(it.p.z);
        break;
      case Kind::GEO_NORMAL:
        put(it.ng.x);
        put(it.ng.y);
        put(it.ng.z);
        break;
      case Kind::SH_NORMAL:
        put(it.shading.n.x);
        put(it.shading.n.y);
        put(it.shading.n.z);
        break;
      case Kind::ALBEDO: {
        Float3 albedo = make_float3(0.f);
        $if (hit & it.has_material()) {
          scene.with_bsdf(it, swl, [&](const device::BSDF &bsdf) { albedo = bsdf.albedo(); });
        };
        put(albedo.x);
        put(albedo.y);
        put(albedo.z);
        break;
      }
      }
    }
  }

private:
  std::vector<std::pair<std::string, Kind>> _aovs;
  std::vector<Integrator *> _nested;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(INTEGRATOR, "aov", luisa::render::AovIntegrator)
