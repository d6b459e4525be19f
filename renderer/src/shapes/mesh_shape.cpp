//===- mesh_shape.cpp - what the triangle-mesh shapes share ----------------===//

#include "mesh_shape.h"

#include <cmath>

namespace luisa::render {

MeshShape::MeshShape(SceneLoader &loader, const Properties &props)
    : Shape{loader, props}, _to_world{props.get_transform("to_world", Transform{})},
      _face_normals{props.get_bool("face_normals", false)} {
  if (!_to_world.is_affine() || !(std::abs(_to_world.determinant3x3()) > 0.0))
    props.error("to_world", "the shape's to_world is singular or not affine");
}

void MeshShape::set_mesh(SceneLoader &loader, const Properties &props, MeshData mesh,
                         bool recompute_normals) {
  if (mesh.triangles.empty())
    props.error(props.desc().describe() + ": the mesh has no triangles");
  size_t n = mesh.positions.size();
  for (const compute::Triangle &t : mesh.triangles)
    if (t.i0 >= n || t.i1 >= n || t.i2 >= n)
      props.error(props.desc().describe() + ": a triangle indexes vertex " +
                  std::to_string(std::max({t.i0, t.i1, t.i2})) + " of " + std::to_string(n));
  for (const float3 &p : mesh.positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      props.error(props.desc().describe() + ": the mesh has a vertex that is not finite");
  if ((!mesh.normals.empty() && mesh.normals.size() != n) || (!mesh.uvs.empty() && mesh.uvs.size() != n))
    props.error(props.desc().describe() + ": the mesh's attributes do not match its vertices");
  if (_face_normals)
    mesh.normals.clear();
  else if (mesh.normals.empty() && recompute_normals)
    compute_vertex_normals(mesh);
  loader.mesh_bytes += mesh.memory_bytes();
  _mesh = std::make_shared<const MeshData>(std::move(mesh));
}

void MeshShape::append_instances(std::vector<ShapeInstance> &out, const Transform &transform) const {
  ShapeInstance instance = make_instance(GeometryKind::MESH, _mesh, transform * _to_world);
  instance.face_normals = _face_normals;
  out.push_back(std::move(instance));
}

} // namespace luisa::render
