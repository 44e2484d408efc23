#include "beltcore/acoustics/mesh_shapes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "beltcore/common/error.hpp"

namespace beltcore {

namespace {

void require_positive_length(const char* key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw InputError(key, "must be finite and > 0", format_number(value));
  }
}

void require_count(const char* key, int value) {
  if (value < 1) throw InputError(key, "must be >= 1", std::to_string(value));
}

}  // namespace

SurfaceMesh sphere_mesh(double radius_m, int subdivisions) {
  require_positive_length("radius_m", radius_m);
  require_count("subdivisions", subdivisions);
  if (subdivisions > 200) {
    throw InputError("subdivisions", "must be <= 200 (800,000 faces)",
                     std::to_string(subdivisions));
  }
  const int s = subdivisions;

  // Icosahedron: 12 vertices (0, +-1, +-phi) and cyclic permutations, 20 faces
  // counter-clockwise seen from outside.
  const double phi = 0.5 * (1.0 + std::sqrt(5.0));
  const std::array<Eigen::Vector3d, 12> ico = {
      Eigen::Vector3d(-1, phi, 0),  Eigen::Vector3d(1, phi, 0),   Eigen::Vector3d(-1, -phi, 0),
      Eigen::Vector3d(1, -phi, 0),  Eigen::Vector3d(0, -1, phi),  Eigen::Vector3d(0, 1, phi),
      Eigen::Vector3d(0, -1, -phi), Eigen::Vector3d(0, 1, -phi),  Eigen::Vector3d(phi, 0, -1),
      Eigen::Vector3d(phi, 0, 1),   Eigen::Vector3d(-phi, 0, -1), Eigen::Vector3d(-phi, 0, 1)};
  const int ico_faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};

  // A grid point is identified by its integer barycentric weights on icosahedron
  // vertices (sorted by vertex), so points on a shared edge or corner are found once
  // from every face and get the same coordinates, bit for bit.
  using Key = std::array<std::pair<int, int>, 3>;
  std::map<Key, int> index_of;
  std::vector<Eigen::Vector3d> points;
  auto point = [&](const int(&f)[3], int i, int j) {
    std::array<std::pair<int, int>, 3> w = {{{f[0], s - i - j}, {f[1], i}, {f[2], j}}};
    std::sort(w.begin(), w.end());
    Key key{};
    int n = 0;
    for (const auto& vw : w) {
      if (vw.second > 0) key[n++] = vw;
    }
    for (; n < 3; ++n) key[n] = {-1, 0};
    const auto it = index_of.find(key);
    if (it != index_of.end()) return it->second;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const auto& vw : key) {
      if (vw.first >= 0) p += (static_cast<double>(vw.second) / s) * ico[vw.first];
    }
    const int index = static_cast<int>(points.size());
    points.push_back(radius_m * p.normalized());
    index_of.emplace(key, index);
    return index;
  };

  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(static_cast<std::size_t>(20 * s * s));
  for (const auto& f : ico_faces) {
    for (int j = 0; j < s; ++j) {
      for (int i = 0; i + j < s; ++i) {
        triangles.push_back({point(f, i, j), point(f, i + 1, j), point(f, i, j + 1)});
        if (i + j + 1 < s) {
          triangles.push_back({point(f, i + 1, j), point(f, i + 1, j + 1), point(f, i, j + 1)});
        }
      }
    }
  }

  SurfaceMesh mesh;
  mesh.vertices_m.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t v = 0; v < points.size(); ++v) {
    mesh.vertices_m.row(static_cast<Eigen::Index>(v)) = points[v].transpose();
  }
  mesh.faces.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int c = 0; c < 3; ++c) mesh.faces(static_cast<Eigen::Index>(t), c) = triangles[t][c];
  }
  return mesh;
}

BoxMesh box_mesh(double length_m, double width_m, double thickness_m, int n_length, int n_width,
                 int n_thickness) {
  require_positive_length("length_m", length_m);
  require_positive_length("width_m", width_m);
  require_positive_length("thickness_m", thickness_m);
  require_count("n_length", n_length);
  require_count("n_width", n_width);
  require_count("n_thickness", n_thickness);
  const std::array<int, 3> n = {n_length, n_width, n_thickness};
  const std::array<double, 3> size = {length_m, width_m, thickness_m};
  if (static_cast<double>(n[0]) * n[1] + static_cast<double>(n[0]) * n[2] +
          static_cast<double>(n[1]) * n[2] >
      400000.0) {
    throw InputError("n_length", "the box would have more than 800,000 faces");
  }

  // Vertices on the lattice (i, j, l), 0 <= i <= n_length, ...; only surface points used.
  std::map<std::array<int, 3>, int> index_of;
  std::vector<Eigen::Vector3d> points;
  auto vertex = [&](const std::array<int, 3>& g) {
    const auto it = index_of.find(g);
    if (it != index_of.end()) return it->second;
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p[a] = size[a] * (static_cast<double>(g[a]) / n[a] - 0.5);
    const int index = static_cast<int>(points.size());
    points.push_back(p);
    index_of.emplace(g, index);
    return index;
  };

  // Six sides: normal along axis a (sign +-1), in-plane axes b, c with e_b x e_c = e_a.
  std::vector<std::array<int, 4>> quads;
  std::vector<int> groups;
  const int order[3] = {2, 0, 1};  // top and bottom first, then the sides
  for (int a : order) {
    const int b = (a + 1) % 3;
    const int c = (a + 2) % 3;
    for (int sign : {+1, -1}) {
      const int group = a == 2 ? (sign > 0 ? kBoxTop : kBoxBottom) : kBoxEdge;
      for (int jc = 0; jc < n[c]; ++jc) {
        for (int ib = 0; ib < n[b]; ++ib) {
          std::array<int, 4> q;
          const int corner[4][2] = {{ib, jc}, {ib + 1, jc}, {ib + 1, jc + 1}, {ib, jc + 1}};
          for (int k = 0; k < 4; ++k) {
            std::array<int, 3> g;
            g[a] = sign > 0 ? n[a] : 0;
            g[b] = corner[k][0];
            g[c] = corner[k][1];
            q[k] = vertex(g);
          }
          if (sign < 0) std::swap(q[1], q[3]);
          quads.push_back(q);
          groups.push_back(group);
        }
      }
    }
  }

  BoxMesh out;
  out.mesh.vertices_m.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t v = 0; v < points.size(); ++v) {
    out.mesh.vertices_m.row(static_cast<Eigen::Index>(v)) = points[v].transpose();
  }
  out.mesh.faces.resize(static_cast<Eigen::Index>(quads.size()), 4);
  out.group.resize(static_cast<Eigen::Index>(quads.size()));
  for (std::size_t f = 0; f < quads.size(); ++f) {
    for (int k = 0; k < 4; ++k) out.mesh.faces(static_cast<Eigen::Index>(f), k) = quads[f][k];
    out.group[static_cast<Eigen::Index>(f)] = groups[f];
  }
  return out;
}

}  // namespace beltcore
