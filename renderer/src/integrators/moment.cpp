//===- moment.cpp - per-pixel first and second moments ----------------------------===//
//
// Mitsuba's `moment`: wraps one or more integrators and outputs, for each,
// its channels and their second moments ("m2_<name>.<channel>"), so that a
// render comes with its per-pixel variance (m2 - mean^2), as Mitsuba's test
// references do. The nested integrators' channels are named "<i>.<channel>"
// after the nested integrator's position unless it is alone.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/integrator.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

class MomentIntegrator final : public Integrator {
public:
  MomentIntegrator(SceneLoader &loader, const Properties &props) : Integrator{props} {
    for (const NodeDesc *desc : props.nodes(NodeKind::INTEGRATOR))
      _nested.push_back(loader.load<Integrator>(*desc));
    if (_nested.empty())
      props.error("the moment integrator needs a nested integrator");
  }

  [[nodiscard]] std::vector<std::string> channels() const override {
    std::vector<std::string> means, squares;
    for (size_t i = 0; i < _nested.size(); ++i)
      for (const std::string &c : _nested[i]->channels()) {
        std::string name = _nested.size() == 1 ? c : std::to_string(i) + "." + c;
        means.push_back(name);
        squares.push_back("m2_" + name);
      }
    means.insert(means.end(), squares.begin(), squares.end());
    return means;
  }
  bool set_max_depth(uint32_t depth) override {
    bool any = false;
    for (Integrator *nested : _nested)
      any |= nested->set_max_depth(depth);
    return any;
  }
  void explain(std::vector<std::string> &lines) const override {
    for (const Integrator *nested : _nested) {
      lines.push_back("  nested: " + nested->plugin());
      nested->explain(lines);
    }
  }
  void sample(const device::DeviceScene &scene, const device::CameraRay &ray,
              device::SamplerState &sampler, std::vector<Float> &out) const override {
    std::vector<Float> values;
    for (const Integrator *nested : _nested)
      nested->sample(scene, ray, sampler, values);
    for (Float &v : values)
      out.emplace_back(v);
    for (Float &v : values)
      out.emplace_back(v * v);
  }

private:
  std::vector<Integrator *> _nested;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(INTEGRATOR, "moment", luisa::render::MomentIntegrator)
