//===- cornell_box.cpp - the Cornell box, as Cornell measured it ---------===//
//
// Geometry and camera from the Cornell Program of Computer Graphics'
// "Cornell Box Data" (http://www.graphics.cornell.edu/online/box/data.html),
// in millimetres: the room is 556 x 548.8 x 559.2, the light a 130 x 105
// opening in the ceiling, the camera at (278, 273, -800) looking along +z
// with a 35 mm lens and a 25 x 25 mm film. Cornell gives the walls as
// quadrilaterals; each becomes two triangles here.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/scene.h"

#include <algorithm>
#include <cmath>

namespace luisa::render {

std::vector<uint32_t> Scene::emitters() const {
  std::vector<uint32_t> result;
  for (uint32_t i = 0; i < triangles.size(); ++i) {
    const float3 &e = triangles[i].emission;
    if (e.x > 0.f || e.y > 0.f || e.z > 0.f)
      result.push_back(i);
  }
  return result;
}

std::vector<MaterialKind> Scene::used_material_kinds() const {
  std::vector<MaterialKind> kinds;
  for (const SceneTriangle &t : triangles) {
    MaterialKind kind = materials.at(t.material).kind;
    if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end())
      kinds.push_back(kind);
  }
  return kinds;
}

namespace {

/// Adds Cornell's quadrilateral a-b-c-d as the triangles (a, b, c) and
/// (a, c, d), oriented so that their front faces `inside` (a point in the
/// room): Cornell does not wind all quadrilaterals the same way.
void add_quad(Scene &scene, float3 a, float3 b, float3 c, float3 d,
              uint32_t material, float3 inside, float3 emission = {}) {
  auto sub = [](float3 u, float3 v) { return float3{u.x - v.x, u.y - v.y, u.z - v.z}; };
  float3 e1 = sub(b, a), e2 = sub(c, a), to_inside = sub(inside, a);
  float3 n{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z,
           e1.x * e2.y - e1.y * e2.x};
  // a-d-c-b is the same quadrilateral wound the other way.
  if (n.x * to_inside.x + n.y * to_inside.y + n.z * to_inside.z < 0.f)
    std::swap(b, d);
  scene.triangles.push_back({a, b, c, material, emission});
  scene.triangles.push_back({a, c, d, material, emission});
}

} // namespace

Scene cornell_box(bool mirror_block) {
  Scene scene;
  scene.name = mirror_block ? "cornell-box-mirror" : "cornell-box";
  // RGB reflectances of Cornell's measured spectra (white, red, green) as
  // they are commonly converted (docs/renderer.md).
  enum : uint32_t { WHITE, RED, GREEN, BLACK, MIRROR_MATERIAL };
  scene.materials = {
      {MaterialKind::DIFFUSE, {0.725f, 0.71f, 0.68f}},
      {MaterialKind::DIFFUSE, {0.63f, 0.065f, 0.05f}},
      {MaterialKind::DIFFUSE, {0.14f, 0.45f, 0.091f}},
      {MaterialKind::DIFFUSE, {0.f, 0.f, 0.f}},
      {MaterialKind::MIRROR, {0.95f, 0.95f, 0.95f}},
  };
  const float3 room_centre{278.f, 274.4f, 279.6f};
  // Floor, ceiling, back wall, the right (green) and left (red) walls.
  add_quad(scene, {552.8f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 559.2f},
           {549.6f, 0.f, 559.2f}, WHITE, room_centre);
  add_quad(scene, {556.f, 548.8f, 0.f}, {556.f, 548.8f, 559.2f},
           {0.f, 548.8f, 559.2f}, {0.f, 548.8f, 0.f}, WHITE, room_centre);
  add_quad(scene, {549.6f, 0.f, 559.2f}, {0.f, 0.f, 559.2f},
           {0.f, 548.8f, 559.2f}, {556.f, 548.8f, 559.2f}, WHITE, room_centre);
  add_quad(scene, {0.f, 0.f, 559.2f}, {0.f, 0.f, 0.f}, {0.f, 548.8f, 0.f},
           {0.f, 548.8f, 559.2f}, GREEN, room_centre);
  add_quad(scene, {552.8f, 0.f, 0.f}, {549.6f, 0.f, 559.2f},
           {556.f, 548.8f, 559.2f}, {556.f, 548.8f, 0.f}, RED, room_centre);
  // The light: Cornell's opening in the ceiling, 0.1 mm below it so that
  // it does not coincide with the ceiling, emitting downwards. Its radiance
  // is the usual RGB conversion of Cornell's measured emission.
  add_quad(scene, {343.f, 548.7f, 227.f}, {343.f, 548.7f, 332.f},
           {213.f, 548.7f, 332.f}, {213.f, 548.7f, 227.f}, BLACK,
           {278.f, 0.f, 279.5f}, {17.f, 12.f, 4.f});
  // The short block: top, then four sides, each facing away from its centre.
  const float3 short_centre{186.f, 82.5f, 168.5f};
  auto away = [](float3 face_point, float3 centre) {
    return float3{2.f * face_point.x - centre.x, 2.f * face_point.y - centre.y,
                  2.f * face_point.z - centre.z};
  };
  auto block_face = [&](float3 a, float3 b, float3 c, float3 d, float3 centre,
                        uint32_t material) {
    float3 mid{(a.x + c.x) * 0.5f, (a.y + c.y) * 0.5f, (a.z + c.z) * 0.5f};
    add_quad(scene, a, b, c, d, material, away(mid, centre));
  };
  block_face({130.f, 165.f, 65.f}, {82.f, 165.f, 225.f}, {240.f, 165.f, 272.f},
             {290.f, 165.f, 114.f}, short_centre, WHITE);
  block_face({290.f, 0.f, 114.f}, {290.f, 165.f, 114.f}, {240.f, 165.f, 272.f},
             {240.f, 0.f, 272.f}, short_centre, WHITE);
  block_face({130.f, 0.f, 65.f}, {130.f, 165.f, 65.f}, {290.f, 165.f, 114.f},
             {290.f, 0.f, 114.f}, short_centre, WHITE);
  block_face({82.f, 0.f, 225.f}, {82.f, 165.f, 225.f}, {130.f, 165.f, 65.f},
             {130.f, 0.f, 65.f}, short_centre, WHITE);
  block_face({240.f, 0.f, 272.f}, {240.f, 165.f, 272.f}, {82.f, 165.f, 225.f},
             {82.f, 0.f, 225.f}, short_centre, WHITE);
  // The tall block.
  const float3 tall_centre{368.5f, 165.f, 351.5f};
  uint32_t tall = mirror_block ? MIRROR_MATERIAL : WHITE;
  block_face({423.f, 330.f, 247.f}, {265.f, 330.f, 296.f}, {314.f, 330.f, 456.f},
             {472.f, 330.f, 406.f}, tall_centre, tall);
  block_face({423.f, 0.f, 247.f}, {423.f, 330.f, 247.f}, {472.f, 330.f, 406.f},
             {472.f, 0.f, 406.f}, tall_centre, tall);
  block_face({472.f, 0.f, 406.f}, {472.f, 330.f, 406.f}, {314.f, 330.f, 456.f},
             {314.f, 0.f, 456.f}, tall_centre, tall);
  block_face({314.f, 0.f, 456.f}, {314.f, 330.f, 456.f}, {265.f, 330.f, 296.f},
             {265.f, 0.f, 296.f}, tall_centre, tall);
  block_face({265.f, 0.f, 296.f}, {265.f, 330.f, 296.f}, {423.f, 330.f, 247.f},
             {423.f, 0.f, 247.f}, tall_centre, tall);
  // 25 mm of film behind a 35 mm lens.
  scene.camera = Camera{{278.f, 273.f, -800.f}, {0.f, 0.f, 1.f}, {0.f, 1.f, 0.f},
                        2.f * std::atan(12.5f / 35.f) * 180.f / 3.14159265358979f};
  return scene;
}

} // namespace luisa::render
