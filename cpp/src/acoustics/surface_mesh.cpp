#include "beltcore/acoustics/surface_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "beltcore/common/error.hpp"

namespace beltcore {

namespace {

std::string shape_text(Eigen::Index rows, Eigen::Index cols) {
  return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

// Corners of a face as the user numbered them, "1, 2, 7".
std::string corner_list(const Eigen::MatrixXi& faces, Eigen::Index f) {
  std::string text;
  for (Eigen::Index c = 0; c < faces.cols(); ++c) {
    if (c > 0) text += ", ";
    text += std::to_string(faces(f, c));
  }
  return text;
}

}  // namespace

std::vector<Panel> make_panels(const SurfaceMesh& mesh) {
  const Eigen::MatrixXd& vertices = mesh.vertices_m;
  const Eigen::MatrixXi& faces = mesh.faces;

  // Shapes and values of the arrays.
  if (vertices.cols() != 3 || vertices.rows() < 4) {
    throw InputError("vertices", "expected shape (n, 3) with n >= 4",
                     shape_text(vertices.rows(), vertices.cols()));
  }
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    if (!vertices.row(v).allFinite()) {
      throw InputError("vertices", "row " + std::to_string(v) + " is not finite");
    }
  }
  if ((faces.cols() != 3 && faces.cols() != 4) || faces.rows() < 4) {
    throw InputError("faces",
                     "expected shape (m, 3) for triangles or (m, 4) for quadrilaterals, m >= 4",
                     shape_text(faces.rows(), faces.cols()));
  }
  const Eigen::Index n_vertices = vertices.rows();
  const int corners = static_cast<int>(faces.cols());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < corners; ++c) {
      const int index = faces(f, c);
      if (index < 0 || index >= n_vertices) {
        throw InputError("faces", "index " + std::to_string(index) + " out of range for " +
                                      std::to_string(n_vertices) + " vertices, in face " +
                                      std::to_string(f));
      }
      for (int d = 0; d < c; ++d) {
        if (faces(f, d) == index) {
          throw InputError("faces", "face " + std::to_string(f) + " repeats vertex " +
                                        std::to_string(index) + " (" + corner_list(faces, f) + ")");
        }
      }
    }
  }

  // Geometry of each face: Newell normal, area, centroid of the fan of triangles.
  const double scale = (vertices.colwise().maxCoeff() - vertices.colwise().minCoeff()).norm();
  std::vector<Panel> panels(static_cast<std::size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    Panel& panel = panels[static_cast<std::size_t>(f)];
    panel.corner_count = corners;
    for (int c = 0; c < corners; ++c) panel.corners_m[c] = vertices.row(faces(f, c)).transpose();
    Eigen::Vector3d area_vector = Eigen::Vector3d::Zero();
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    const Eigen::Vector3d& a = panel.corners_m[0];
    for (int c = 1; c + 1 < corners; ++c) {
      const Eigen::Vector3d t = 0.5 * (panel.corners_m[c] - a).cross(panel.corners_m[c + 1] - a);
      area_vector += t;
      moment += t.norm() * (a + panel.corners_m[c] + panel.corners_m[c + 1]) / 3.0;
    }
    panel.area_m2 = area_vector.norm();
    if (!(panel.area_m2 > 1e-14 * scale * scale)) {
      throw InputError("faces", "face " + std::to_string(f) + " has zero area (vertices " +
                                    corner_list(faces, f) + ")");
    }
    panel.normal = area_vector / panel.area_m2;
    double fan_area = 0.0;
    for (int c = 1; c + 1 < corners; ++c) {
      fan_area += 0.5 * (panel.corners_m[c] - a).cross(panel.corners_m[c + 1] - a).norm();
    }
    panel.centroid_m = moment / fan_area;
    for (int c = 0; c < corners; ++c) {
      for (int d = 0; d < c; ++d) {
        panel.diameter_m =
            std::max(panel.diameter_m, (panel.corners_m[c] - panel.corners_m[d]).norm());
      }
    }
    if (corners == 4) {
      // Planar and convex: every corner on the plane, every corner turning the same way.
      for (int c = 0; c < 4; ++c) {
        const double off = std::abs((panel.corners_m[c] - panel.centroid_m).dot(panel.normal));
        if (off > 1e-4 * panel.diameter_m) {
          throw InputError("faces", "quadrilateral " + std::to_string(f) +
                                        " is not planar (a corner lies off its plane by " +
                                        format_number(off / panel.diameter_m) + " of its size)");
        }
        const Eigen::Vector3d& p = panel.corners_m[c];
        const Eigen::Vector3d& q = panel.corners_m[(c + 1) % 4];
        const Eigen::Vector3d& r = panel.corners_m[(c + 2) % 4];
        if ((q - p).cross(r - q).dot(panel.normal) <= 0.0) {
          throw InputError("faces", "quadrilateral " + std::to_string(f) +
                                        " is not convex (vertices " + corner_list(faces, f) + ")");
        }
      }
    }
  }

  // A closed, consistently oriented surface: each directed edge once, and its reverse once.
  std::map<std::pair<int, int>, Eigen::Index> edge_face;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < corners; ++c) {
      const std::pair<int, int> edge(faces(f, c), faces(f, (c + 1) % corners));
      const auto [it, inserted] = edge_face.emplace(edge, f);
      if (!inserted) {
        throw InputError("faces", "edge " + std::to_string(edge.first) + "-" +
                                      std::to_string(edge.second) + " runs the same way in faces " +
                                      std::to_string(it->second) + " and " + std::to_string(f) +
                                      ": faces must all be counter-clockwise seen from outside");
      }
    }
  }
  for (const auto& [edge, f] : edge_face) {
    if (edge_face.count({edge.second, edge.first}) == 0) {
      throw InputError("faces", "the surface is not closed: edge " + std::to_string(edge.first) +
                                    "-" + std::to_string(edge.second) + " of face " +
                                    std::to_string(f) + " belongs to no other face");
    }
  }

  // Orientation: a closed surface with outward normals encloses a positive volume.
  double volume = 0.0;
  for (const Panel& panel : panels) volume += panel.centroid_m.dot(panel.normal) * panel.area_m2;
  volume /= 3.0;
  if (!(volume > 0.0)) {
    throw InputError("faces",
                     "the surface encloses a negative volume: faces must be counter-clockwise "
                     "seen from outside, not clockwise",
                     format_number(volume) + " m^3");
  }
  return panels;
}

Panel mirror_panel(const Panel& panel, double plane_z_m) {
  Panel image = panel;
  auto reflect = [plane_z_m](Eigen::Vector3d p) {
    p.z() = 2.0 * plane_z_m - p.z();
    return p;
  };
  for (int c = 0; c < panel.corner_count; ++c) image.corners_m[c] = reflect(panel.corners_m[c]);
  image.centroid_m = reflect(panel.centroid_m);
  image.normal.z() = -panel.normal.z();
  return image;
}

}  // namespace beltcore
