//===- mesh_attribute.cpp - a mesh's vertex or face attribute as a texture ----===//
//
// Mitsuba's `mesh_attribute`:
//
// | parameter | default | |
// |---|---|---|
// | name | - | the attribute: "vertex_color" (a mesh's vertex colours), "face_color", or any other "vertex_<name>" / "face_<name>" its PLY file holds (mesh_loaders.h) |
// | scale | 1 | a factor on the value |
//
// Vertex attributes are interpolated at the hit's barycentrics, face
// attributes constant per triangle; a scalar attribute is grey. Shapes
// without the attribute (analytic shapes, meshes whose file has none) read
// 0, where Mitsuba raises an error at render time; a scene where no shape
// has it is an error. The average (what plastic's lobe weights and light
// power estimates use) is the attribute's mean over the vertices or faces
// of the meshes loaded so far that have it, an error where there is none
// yet (Mitsuba's mesh_attribute has no mean at all).
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/shape.h"
#include "luisa/render/base/texture.h"
#include "luisa/render/loaders/mesh_loaders.h"

#include <algorithm>

namespace luisa::render {

using namespace luisa::compute;

class MeshAttributeTexture final : public Texture {
public:
  MeshAttributeTexture(SceneLoader &loader, const Properties &props)
      : Texture{props}, _loader{&loader} {
    _name = props.get_string("name");
    if (!_name.starts_with("vertex_") && !_name.starts_with("face_"))
      props.error("name", "a mesh attribute's name starts with \"vertex_\" or \"face_\", not \"" +
                              _name + "\"");
    _scale = static_cast<float>(props.get_float("scale", 1.0));
  }
  [[nodiscard]] float3 average() const override {
    double3 sum{0.0, 0.0, 0.0};
    size_t count = 0;
    for (const auto &node : _loader->nodes()) {
      auto *shape = dynamic_cast<const Shape *>(node.get());
      if (!shape || shape->is_group())
        continue;
      std::vector<ShapeInstance> instances;
      shape->append_instances(instances, Transform{});
      for (const ShapeInstance &instance : instances) {
        if (!instance.mesh)
          continue;
        const MeshData &mesh = *instance.mesh;
        if (const MeshAttribute *a = mesh.attribute(_name)) {
          uint32_t d = std::max<uint32_t>(a->dimension, 1u);
          for (size_t k = 0; k + d <= a->values.size(); k += d, ++count)
            for (uint32_t c = 0; c < 3; ++c)
              sum[c] += a->values[k + std::min(c, d - 1u)];
        } else if (_name == "vertex_color") {
          for (float3 rgb : mesh.colors)
            sum = sum + double3{rgb.x, rgb.y, rgb.z};
          count += mesh.colors.size();
        }
      }
    }
    if (count == 0)
      throw SceneError{location(), "mesh_attribute texture: its mean is needed here, but no mesh "
                                   "loaded so far has the attribute \"" + _name + "\""};
    double inv = double(_scale) / double(count);
    return float3{float(sum.x * inv), float(sum.y * inv), float(sum.z * inv)};
  }
  void encode(ParameterEncoder &encoder) const override {
    std::optional<uint32_t> table = encoder.context().mesh_attribute_table(_name);
    if (!table)
      throw SceneError{location(), "mesh_attribute texture: no shape of the scene has the attribute \"" +
                                       _name + "\""};
    encoder.write(*table);
    encoder.write(_scale);
  }
  Float4 evaluate(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
                  const device::SampledWavelengths &, const device::DeviceScene &scene) const override {
    UInt table = parameters.read_uint();
    Float scale = parameters.read_float();
    UInt entry = it.instance * 3u;
    UInt values = scene.read_word(table, entry);
    Float3 value = make_float3(0.f);
    $if (values != ~0u) {
      auto fetch = [&](Expr<uint> element) {
        UInt base = element * 3u;
        return make_float3(as<float>(scene.read_word(values, base)),
                           as<float>(scene.read_word(values, base + 1u)),
                           as<float>(scene.read_word(values, base + 2u)));
      };
      $if (scene.read_word(table, entry + 1u) != 0u) {
        value = fetch(it.primitive);
      } $else {
        UInt triangles = scene.read_word(table, entry + 2u);
        UInt corner = it.primitive * 3u;
        UInt i0 = scene.read_word(triangles, corner);
        UInt i1 = scene.read_word(triangles, corner + 1u);
        UInt i2 = scene.read_word(triangles, corner + 2u);
        Float b1 = it.barycentrics.x, b2 = it.barycentrics.y;
        value = fetch(i0) * (1.f - b1 - b2) + fetch(i1) * b1 + fetch(i2) * b2;
      };
    };
    return make_float4(value * scale, 1.f);
  }

private:
  SceneLoader *_loader;
  std::string _name;
  float _scale = 1.f;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(TEXTURE, "mesh_attribute", luisa::render::MeshAttributeTexture)
