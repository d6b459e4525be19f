//===- medium.h - participating media (placeholder) -------------*- C++ -*-===//
//
// The interface media will implement (the participating-media issue); no
// medium plugin exists yet, so a scene that names one is refused where it
// does, with a message, rather than rendered without it.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene_node.h"

namespace luisa::render {

class Medium : public SceneNode {
public:
  using SceneNode::SceneNode;
};

} // namespace luisa::render
