//===- analytic_shape.h - what sphere, disk and cylinder share ---*- C++ -*-===//
#pragma once

#include "luisa/render/base/scene.h"
#include "luisa/render/base/shape.h"

namespace luisa::render {

/// An analytic primitive placed by the transform from its unit shape
/// (unit sphere, unit disk, unit cylinder) to the world.
class AnalyticShape : public Shape {
public:
  AnalyticShape(SceneLoader &loader, const Properties &props, GeometryKind kind,
                const Transform &unit_to_world);
  void append_instances(std::vector<ShapeInstance> &out, const Transform &transform) const override {
    out.push_back(make_instance(_kind, nullptr, transform * _unit_to_world));
  }

private:
  GeometryKind _kind;
  Transform _unit_to_world;
};

} // namespace luisa::render
