#include <meltsim/geometry/mesh_check.hpp>
#include <meltsim/geometry/triangle_mesh.hpp>

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

using namespace meltsim::geometry;

namespace {
// Unit cube [0,1]^3 as 12 outward triangles.
TriangleMesh cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}
}  // namespace

TEST(TriangleMesh, CubeVolumeAreaAndBounds) {
  const TriangleMesh m = cube();
  EXPECT_NEAR(m.signed_volume(), 1.0, 1e-14);
  EXPECT_NEAR(m.area(), 6.0, 1e-14);
  EXPECT_EQ(m.bounds().lo, Vec3(0, 0, 0));
  EXPECT_EQ(m.bounds().hi, Vec3(1, 1, 1));
}

TEST(TriangleMesh, FlipNegatesVolume) {
  TriangleMesh m = cube();
  m.flip();
  EXPECT_NEAR(m.signed_volume(), -1.0, 1e-14);
}

TEST(TriangleMesh, WeldMergesSoupAndDropsDegenerates) {
  const TriangleMesh indexed = cube();
  TriangleMesh soup;
  for (const auto& t : indexed.triangles) {
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(indexed.vertices[t[k]] + Vec3::Constant(1e-12 * k));
    const auto n = static_cast<std::uint32_t>(soup.vertices.size());
    soup.triangles.push_back({n - 3, n - 2, n - 1});
  }
  soup.vertices.push_back(Vec3(0, 0, 0));
  soup.triangles.push_back({0, 0, static_cast<std::uint32_t>(soup.vertices.size() - 1)});  // degenerate
  soup.weld(1e-9);
  EXPECT_EQ(soup.vertices.size(), 8u);
  EXPECT_EQ(soup.triangles.size(), 12u);
}

TEST(TriangleMesh, WeldRefusesCoordinatesBeyondItsGrid) {
  TriangleMesh m = cube();
  EXPECT_NO_THROW(TriangleMesh(m).weld(1e-9));
  m.vertices[3].x() = 2 * weld_range(1e-9);
  EXPECT_THROW(m.weld(1e-9), std::out_of_range);
  m.vertices[3].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(m.weld(1e-9), std::out_of_range);
}

TEST(MeshCheck, CubeIsClosedOutwardAndClean) {
  const MeshReport r = check_mesh(cube());
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.outward_oriented);
  EXPECT_EQ(r.self_intersections, 0u);
  EXPECT_NEAR(r.volume, 1.0, 1e-12);
}

TEST(MeshCheck, InvertedCubeIsNotOutwardAndGetsFixed) {
  TriangleMesh m = cube();
  m.flip();
  EXPECT_FALSE(check_mesh(m).outward_oriented);
  ASSERT_TRUE(orient_outward(m));
  EXPECT_TRUE(check_mesh(m).outward_oriented);
  EXPECT_NEAR(m.signed_volume(), 1.0, 1e-12);
}

TEST(MeshCheck, OpenMeshIsNotClosed) {
  TriangleMesh m = cube();
  m.triangles.pop_back();
  EXPECT_FALSE(check_mesh(m).closed);
  EXPECT_FALSE(orient_outward(m));
}

TEST(MeshCheck, MixedOrientationIsRepairedByOrientOutward) {
  TriangleMesh m = cube();
  std::swap(m.triangles[3][1], m.triangles[3][2]);  // one face flipped, as gmsh may emit
  EXPECT_FALSE(check_mesh(m).closed);                // not a consistently oriented closed surface
  ASSERT_TRUE(orient_outward(m));
  const MeshReport r = check_mesh(m);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.outward_oriented);
}

TEST(MeshCheck, IntersectingCubesAreReported) {
  TriangleMesh a = cube(), b = cube();
  for (auto& v : b.vertices) v += Vec3(0.5, 0.5, 0.5);
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  EXPECT_GT(check_mesh(a).self_intersections, 0u);
}
