// The meshes built in code, checked by closed forms: enclosed volume by the
// divergence theorem (a closed mesh with outward windings), surface area, and
// every triangle's winding agreeing with its vertices' normals.
#include <gtest/gtest.h>

#include <cmath>

#include "core/math.h"
#include "renderer/mesh.h"

namespace projmark {
namespace {

struct Measure {
  double volume = 0, area = 0;
  int windingAgainstNormal = 0;  // triangles whose winding normal opposes the vertex normals
};

Measure measure(const TriangleMesh& m) {
  Measure out;
  for (std::size_t t = 0; t < m.triangleCount(); ++t) {
    const std::uint32_t i = m.indices[3 * t], j = m.indices[3 * t + 1], k = m.indices[3 * t + 2];
    const Eigen::Vector3d a = m.positions[i].cast<double>(), b = m.positions[j].cast<double>(),
                          c = m.positions[k].cast<double>();
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    out.area += 0.5 * cross.norm();
    out.volume += a.dot(b.cross(c)) / 6.0;  // signed tetrahedron with the origin
    const Eigen::Vector3d n = (m.normals[i] + m.normals[j] + m.normals[k]).cast<double>();
    if (cross.dot(n) <= 0) ++out.windingAgainstNormal;
  }
  return out;
}

TEST(MeshShapes, BoxIsClosedWithOutwardWindingsVolumeAndArea) {
  const double sx = 0.03, sy = 0.05, sz = 0.007;
  const TriangleMesh box = makeBoxMesh(sx, sy, sz);
  ASSERT_EQ(box.triangleCount(), 12u);
  const Measure m = measure(box);
  EXPECT_NEAR(m.volume, sx * sy * sz, 1e-12);
  EXPECT_NEAR(m.area, 2 * (sx * sy + sy * sz + sz * sx), 1e-10);
  EXPECT_EQ(m.windingAgainstNormal, 0);
  const Eigen::AlignedBox3f b = box.bounds();
  EXPECT_NEAR(b.min().z(), -0.5 * sz, 1e-9);
  EXPECT_NEAR(b.max().x(), 0.5 * sx, 1e-9);
}

TEST(MeshShapes, CylinderIsAClosedPrismOfItsPolygon) {
  const double r = 0.012, h = 0.04;
  const int n = 24;
  const TriangleMesh cyl = makeCylinderMesh(r, h, n);
  const Measure m = measure(cyl);
  // The inscribed regular n-gon: area n/2 r^2 sin(2 pi / n), side 2 r sin(pi / n).
  const double polygon = 0.5 * n * r * r * std::sin(2 * kPi / n);
  const double perimeter = n * 2 * r * std::sin(kPi / n);
  EXPECT_NEAR(m.volume, polygon * h, 1e-6 * polygon * h);  // float vertices
  EXPECT_NEAR(m.area, 2 * polygon + perimeter * h, 1e-6 * m.area);
  EXPECT_EQ(m.windingAgainstNormal, 0);
  // The mantle's normals are radial and unit.
  for (std::size_t v = 0; v < cyl.normals.size(); ++v) {
    EXPECT_NEAR(cyl.normals[v].norm(), 1.0f, 1e-6f);
    if (std::abs(cyl.normals[v].z()) < 0.5f) {
      EXPECT_NEAR(cyl.normals[v].head<2>().dot(cyl.positions[v].head<2>()) / r, 1.0, 1e-5);
    }
  }
}

}  // namespace
}  // namespace projmark
