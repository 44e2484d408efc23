#pragma once
/// Surface meshes for the boundary element method: a closed surface of flat triangles or
/// quadrilaterals, checked once and turned into panels (corners, centroid, normal, area).
/// Math utilities: nothing here knows about belts.

#include <Eigen/Core>
#include <array>
#include <vector>

namespace beltcore {

/// A closed surface mesh as the user gives it.
struct SurfaceMesh {
  /// Vertex positions (n x 3), m.
  Eigen::MatrixXd vertices_m;
  /// Vertex indices of each face (m x 3 for triangles, m x 4 for quadrilaterals), 0-based,
  /// counter-clockwise seen from outside (the fluid side), so that the right-hand normal
  /// points into the fluid.
  Eigen::MatrixXi faces;
};

/// One flat face as the boundary integrals see it.
struct Panel {
  /// Corners (corner_count of them), counter-clockwise seen from outside, m.
  std::array<Eigen::Vector3d, 4> corners_m;
  int corner_count = 3;
  /// Area centroid (the collocation point), m.
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();
  /// Unit normal pointing out of the body, into the fluid.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  /// Area, m^2.
  double area_m2 = 0.0;
  /// Largest distance between two corners, m.
  double diameter_m = 0.0;
};

/// Checks a mesh and returns its panels, one per face, in face order.
///
/// Rules: vertices (n x 3) finite; faces (m x 3 or m x 4) with indices in range, no
/// vertex repeated in a face, no face of zero area; quadrilaterals planar (corners off
/// their plane by less than 1e-4 of their size) and convex; the surface closed and
/// consistently oriented (every edge shared by exactly two faces that run it in opposite
/// directions) and enclosing a positive volume (counter-clockwise seen from outside).
/// Throws InputError naming the argument ("vertices" or "faces"), the rule and the value.
std::vector<Panel> make_panels(const SurfaceMesh& mesh);

/// Mirror image of a panel in the plane z = plane_z_m (corners, centroid and normal
/// reflected; area and size unchanged). Used for the image method of a rigid plane.
Panel mirror_panel(const Panel& panel, double plane_z_m);

}  // namespace beltcore
