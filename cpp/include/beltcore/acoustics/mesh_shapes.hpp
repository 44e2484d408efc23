#pragma once
/// Closed surface meshes of simple shapes for the boundary element method: a geodesic
/// sphere (triangles) and a box (quadrilaterals), faces counter-clockwise seen from outside.

#include <Eigen/Core>

#include "beltcore/acoustics/surface_mesh.hpp"

namespace beltcore {

/// Geodesic sphere about the origin: each edge of an icosahedron divided into
/// `subdivisions` parts, the points projected onto the sphere. 20 s^2 triangles,
/// 10 s^2 + 2 vertices (s = 10: 2,000 triangles). radius_m: > 0, m. subdivisions: >= 1.
/// Throws InputError for bad arguments.
SurfaceMesh sphere_mesh(double radius_m, int subdivisions);

/// Face groups of box_mesh.
enum BoxFaceGroup : int { kBoxTop = 0, kBoxBottom = 1, kBoxEdge = 2 };

/// A box mesh and the group of each face.
struct BoxMesh {
  SurfaceMesh mesh;
  /// Per face (m): kBoxTop (normal +z), kBoxBottom (normal -z) or kBoxEdge (the four sides).
  Eigen::VectorXi group;
};

/// Closed box centred on the origin, length along x, width along y, thickness along z
/// (m, each > 0), of uniform quadrilaterals: n_length x n_width on the top and bottom,
/// n_length x n_thickness and n_width x n_thickness on the sides (each count >= 1).
/// 2 (nl nw + nl nt + nw nt) faces. Throws InputError for bad arguments.
BoxMesh box_mesh(double length_m, double width_m, double thickness_m, int n_length, int n_width,
                 int n_thickness);

}  // namespace beltcore
