//===- shapegroup.cpp - shapes placed only by instances ------------------------===//
//
// Mitsuba's `shapegroup`: nested shapes (no emitters) that are not rendered
// themselves; each `instance` shape that references the group places all of
// them with its own to_world, sharing their meshes (instance.cpp).
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/scene.h"
#include "luisa/render/base/shape.h"

namespace luisa::render {

class ShapeGroup final : public Shape {
public:
  ShapeGroup(SceneLoader &loader, const Properties &props) : Shape{loader, props} {
    for (const NodeDesc *desc : props.nodes(NodeKind::SHAPE)) {
      Shape *shape = loader.load<Shape>(*desc);
      if (shape->is_group())
        throw SceneError{desc->location, "a shapegroup cannot contain another shapegroup"};
      if (shape->emitter())
        throw SceneError{desc->location, "shapes in a shapegroup cannot be emitters"};
      _shapes.push_back(shape);
    }
    if (_shapes.empty())
      props.error("the shapegroup has no shapes");
  }
  [[nodiscard]] bool is_group() const noexcept override { return true; }
  void append_instances(std::vector<ShapeInstance> &out, const Transform &transform) const override {
    for (const Shape *shape : _shapes)
      shape->append_instances(out, transform);
  }

private:
  std::vector<const Shape *> _shapes;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "shapegroup", luisa::render::ShapeGroup)
