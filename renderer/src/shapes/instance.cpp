//===- instance.cpp - a shape group placed again ---------------------------------===//
//
// Mitsuba's `instance`: a reference to a `shapegroup` and a `to_world`; the
// group's shapes are placed by to_world after their own transforms, sharing
// their meshes with every other instance of the group.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/scene.h"
#include "luisa/render/base/shape.h"

namespace luisa::render {

class InstanceShape final : public Shape {
public:
  InstanceShape(SceneLoader &loader, const Properties &props)
      : Shape{loader, props}, _to_world{props.get_transform("to_world", Transform{})} {
    std::vector<const NodeDesc *> groups = props.nodes(NodeKind::SHAPE);
    if (groups.size() != 1)
      props.error("an instance references exactly one shapegroup");
    _group = loader.load<Shape>(*groups.front());
    if (!_group->is_group())
      throw SceneError{groups.front()->location, "an instance must reference a shapegroup, not a " +
                                                    groups.front()->describe()};
  }
  void append_instances(std::vector<ShapeInstance> &out, const Transform &transform) const override {
    _group->append_instances(out, transform * _to_world);
  }

private:
  const Shape *_group = nullptr;
  Transform _to_world;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "instance", luisa::render::InstanceShape)
