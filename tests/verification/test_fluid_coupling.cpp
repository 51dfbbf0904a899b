// The fluid grid's coupling to the particles and the melt (physics.fluid, mode static): the divided
// void fraction against the analytic volume of a sphere cut by a cell face, the melt pool and its
// books, a whole melting run through the program, and bad fluid input.
#include "../support/run_command.hpp"
#include "../support/files.hpp"
#include "../support/meshes.hpp"

#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/solver/fluid/fluid_system.hpp>
#include <meltsim/solver/fluid/melt_field.hpp>
#include <meltsim/solver/fluid/swept_cells.hpp>
#include <meltsim/solver/fluid/void_fraction.hpp>

#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

using namespace meltsim::solver;
using meltsim::geometry::Vec3;
namespace fs = std::filesystem;

namespace {
fluid::Grid grid(int nx, int ny, int nz, double h) {
  fluid::Grid g;
  g.h = h, g.nx = nx, g.ny = ny, g.nz = nz;
  return g;
}
double sphere_volume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

using meltsim::test::slurp;
fs::path scene_file(const std::string& name, const std::string& text) { return meltsim::test::write_file("meltsim_fluid_test", name, text); }
}  // namespace

// Every sub-point lands in some cell (outside the grid: the nearest), so the grid holds exactly the
// particles' volume.
TEST(DividedVoidFraction, TheGridHoldsExactlyTheParticlesVolume) {
  const auto g = grid(6, 5, 4, 4e-3);
  dem::Particles p;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-2e-3, 26e-3), rad(0.5e-3, 2e-3);
  double total = 0;
  for (int k = 0; k < 300; ++k) {
    const double r = rad(rng);
    p.add(pos(rng), pos(rng) * 0.8, pos(rng) * 0.66, r);
    total += sphere_volume(r);
  }
  std::vector<double> solid;
  fluid::DividedVoidFraction::solid_volume(p, g, solid);
  double sum = 0;
  for (double v : solid) sum += v;
  EXPECT_NEAR(sum / total, 1.0, 1e-12);
}

// A sphere across a cell face: the share in the far cell against the analytic cap volume
// pi c^2 (3 r - c) / 3 (c = r - s, s the centre's distance from the face), over s in [-r, r].
// The centre model is off by up to 0.5 of the sphere here; the divided model must do far better.
TEST(DividedVoidFraction, ASphereAcrossACellFaceIsSharedAsTheSphericalCap) {
  const double h = 4e-3, r = 1.75e-3;
  const auto g = grid(2, 1, 1, h);
  double worst = 0, worst_centre = 0, sum_err = 0;
  int n = 0;
  for (double s = -r; s <= r + 1e-12; s += r / 50, ++n) {
    dem::Particles p;
    p.add(h - s, 0.5 * h, 0.5 * h, r);  // the face at x = h; the centre s before it
    std::vector<double> solid;
    fluid::DividedVoidFraction::solid_volume(p, g, solid);
    const double c = r - s, cap = std::numbers::pi * c * c * (3 * r - c) / 3 / sphere_volume(r);
    const double share = solid[1] / sphere_volume(r);
    worst = std::max(worst, std::abs(share - cap));
    sum_err += std::abs(share - cap);
    worst_centre = std::max(worst_centre, std::abs((s < 0 ? 1.0 : 0.0) - cap));
  }
  std::printf("divided void fraction vs the spherical cap: worst %.4f, mean %.4f of the sphere (centre model: worst %.3f)\n",
              worst, sum_err / n, worst_centre);
  EXPECT_LT(worst, 0.08);
  EXPECT_LT(sum_err / n, 0.025);
  EXPECT_LT(worst, worst_centre / 6);
}

TEST(DividedVoidFraction, VoidFractionIsBoundedAndFollowsTheOpenRoom) {
  const auto g = grid(1, 1, 1, 4e-3);
  std::vector<double> eps;
  fluid::DividedVoidFraction::void_fraction({0.25 * g.cell_volume()}, {1.0f}, g, eps);
  EXPECT_NEAR(eps[0], 0.75, 1e-14);
  fluid::DividedVoidFraction::void_fraction({0.25 * g.cell_volume()}, {0.5f}, g, eps);
  EXPECT_NEAR(eps[0], 0.5, 1e-14);  // the particle fills half of the open half
  fluid::DividedVoidFraction::void_fraction({2.0 * g.cell_volume()}, {1.0f}, g, eps);
  EXPECT_EQ(eps[0], fluid::DividedVoidFraction::kMinimum);
}

// Melt formed in one top cell of a closed 4 x 4 x 6 box: the cell keeps what fits (static mode: melt
// stays where it forms), the surplus fills a pool from the bottom. With 2.5 layers of melt: the
// source cell full, layers 0 and 1 full, 7 of the 16 cells of layer 2, and not a bit lost.
TEST(MeltField, SurplusFillsAPoolFromTheBottom) {
  const auto g = grid(4, 4, 6, 1e-3);
  fluid::MeltField melt(g, 750, Vec3(0, 0, -9.81));
  const std::vector<float> open(g.cells(), 1.0f);
  const std::vector<double> eps(g.cells(), 1.0);
  const std::vector<std::uint8_t> outlet(g.cells(), 0);
  const double layer = 16 * g.cell_volume();
  melt.add(g.index(1, 2, 5), 2.5 * layer * 750);
  melt.settle(open, eps, outlet);
  for (int k = 0; k < g.nz; ++k) {
    double a = 0;
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) a += melt.alpha(g.index(i, j, k)) / 16;
    EXPECT_NEAR(a, k < 2 ? 1.0 : k == 2 ? 7.0 / 16 : k == 5 ? 1.0 / 16 : 0.0, 1e-12) << "layer " << k;
  }
  EXPECT_LE(melt.max_alpha(), 1 + 1e-12);
  EXPECT_NEAR(melt.alpha(g.index(1, 2, 5)), 1.0, 1e-12);
  EXPECT_LT(melt.balance_error(), 1e-14);
}

// Particles moving into melt push it out: the surplus of a cell whose void fraction drops goes
// elsewhere, and melt that reaches an outlet leaves the books as melt_out.
TEST(MeltField, AnOutletTakesWhatReachesIt) {
  const auto g = grid(3, 1, 3, 1e-3);
  fluid::MeltField melt(g, 750, Vec3(0, 0, -9.81));
  const std::vector<float> open(g.cells(), 1.0f);
  std::vector<double> eps(g.cells(), 1.0);
  std::vector<std::uint8_t> outlet(g.cells(), 0);
  outlet[g.index(2, 0, 0)] = 1;  // the bottom right cell
  const double kg = 750 * g.cell_volume();
  for (int i = 0; i < 2; ++i) melt.add(g.index(i, 0, 0), 0.9 * kg);  // the bottom left cells nearly full
  melt.settle(open, eps, outlet);
  EXPECT_NEAR(melt.out(), 0.0, 1e-20);
  eps[g.index(0, 0, 0)] = 0.4;  // particles pack into the first cell: 0.5 of a cell must go
  melt.settle(open, eps, outlet);
  EXPECT_NEAR(melt.alpha(g.index(0, 0, 0)), 1.0, 1e-12);
  EXPECT_NEAR(melt.out(), 0.4 * kg, 1e-12 * kg);  // the neighbour had room for 0.1, the outlet took the rest
  EXPECT_NEAR(melt.alpha(g.index(1, 0, 0)), 1.0, 1e-12);
  EXPECT_LT(melt.balance_error(), 1e-14);
}

TEST(MeltField, NoRoomLeftStopsWithAMessage) {
  const auto g = grid(2, 1, 1, 1e-3);
  fluid::MeltField melt(g, 750, Vec3(0, 0, -9.81));
  melt.add(0, 750 * 3 * g.cell_volume());
  EXPECT_THROW(melt.settle({1.0f, 1.0f}, {1.0, 1.0}, {0, 0}), std::runtime_error);
}

// A granule that got under a wall melts in a pocket cut off from the fluid domain (here one
// nearly closed cell behind a closed one): what does not fit leaves the books as melt_out (and
// out_of_reach) instead of stopping the run; the domain's own melt stays.
TEST(MeltField, APocketsOverflowLeavesTheDomain) {
  const auto g = grid(10, 1, 1, 1e-3);
  fluid::MeltField melt(g, 750, Vec3(0, 0, -9.81));
  std::vector<float> open(g.cells(), 1.0f);
  open[8] = 0.0f, open[9] = 0.01f;  // cell 9: a pocket with 1 % of a cell of room
  const std::vector<double> eps(g.cells(), 1.0);
  const std::vector<std::uint8_t> outlet(g.cells(), 0);
  const double kg = 750 * g.cell_volume();
  melt.add(0, 0.5 * kg);
  melt.add(9, 0.1 * kg);
  melt.settle(open, eps, outlet);
  EXPECT_NEAR(melt.out_of_reach(), 0.09 * kg, 1e-8 * kg);  // open fractions are floats
  EXPECT_DOUBLE_EQ(melt.out(), melt.out_of_reach());
  EXPECT_NEAR(melt.alpha(9), 1.0, 1e-12);
  EXPECT_NEAR(melt.alpha(0), 0.5, 1e-12);
  EXPECT_LT(melt.balance_error(), 1e-14);
}

using meltsim::test::cube;

// Air in 2 mm cells over x, y in [-half, half], z in [0, 16 mm]: the grid the moving-part tests share.
static fluid::FluidSettings gas_in_cells_of_2mm(double half) {
  fluid::FluidSettings fs;
  meltsim::geometry::Aabb box;
  box.expand(Vec3(-half, -half, 0));
  box.expand(Vec3(half, half, 0.016));
  fs.grid = fluid::Grid::covering(box, 2e-3);
  fs.properties = {1.0, 1000.0, 0.03, 750, 2000, 0.2, 418.15};
  return fs;
}

// The open fraction follows moving parts: after the part turned (or moved) the cells it swept are
// classified again, and the result equals a fresh classification in the new pose, cell for cell.
TEST(FluidSystem, OpenFractionFollowsMovingParts) {
  const auto mesh = cube(Vec3(0.012, -0.004, 0.004), Vec3(0.02, 0.004, 0.012));
  ASSERT_GT(mesh.signed_volume(), 0);
  const meltsim::geometry::SurfaceQuery query(mesh);
  for (const bool rotating : {true, false}) {
    dem::RigidMotion motion = rotating ? dem::RigidMotion::rotate(Vec3::UnitZ(), Vec3::Zero(), 60.0)
                                       : dem::RigidMotion::translate(Vec3(0, 0.1, 0));
    const fluid::FluidSettings fs = gas_in_cells_of_2mm(0.03);
    fluid::FluidSolid solid;
    solid.query = &query, solid.motion = &motion, solid.body_box = mesh.bounds();
    fluid::FluidSystem moving(fs, {solid});
    const dem::Particles none;
    const double before = moving.open_volume();
    for (int k = 0; k < 20; ++k) {
      motion.advance(0.0025, Vec3::Zero());  // 20 x 2.5 ms: 0.31 rad, or 5 mm
      moving.couple(none, 0.0025);
    }
    fluid::FluidSystem fresh(fs, {solid});  // built in the final pose
    int differ = 0;
    for (std::size_t c = 0; c < fresh.grid().cells(); ++c) differ += moving.open_fraction()[c] != fresh.open_fraction()[c];
    std::printf("%s part: %zu re-classifications, %d cells differ from a fresh classification, open volume %.4g -> %.4g cm3\n",
                rotating ? "rotating" : "translating", moving.mask_updates(), differ, before * 1e6, moving.open_volume() * 1e6);
    EXPECT_EQ(differ, 0);
    EXPECT_GT(moving.mask_updates(), 2u);
    // a rigid part keeps its volume: the sampled volume changes only by the sampling error (1 mm sub-points)
    EXPECT_NEAR(moving.open_volume(), before, 0.1 * mesh.signed_volume());
  }
}

// A granule pressed between the stamp and the ring, far from a groove, has only closed cells
// around it for more than two cells: its heat and melt go to the nearest open cell all the same,
// and the fluid's books take them (a fast run stopped at 55.7 s on "far from any open fluid cell").
TEST(FluidSystem, AParticleDeepInClosedCellsTradesWithTheNearestOpenOne) {
  const fluid::FluidSettings fs = gas_in_cells_of_2mm(0.03);  // 8 layers of 2 mm cells
  fluid::FluidSolid below;  // everything under z = 14 mm is wall: only the top layer is open
  below.axis = 2, below.position = 0.014, below.sign = 1;
  fluid::FluidSystem fluid(fs, {below});
  const dem::Particles none;
  fluid.couple(none, 1e-4);  // the cells' contents
  const Vec3 deep(0.001, -0.002, 0.003);  // in the second layer, five layers under the open one
  const double before = fluid.energy().stored(), melt_before = fluid.melt().mass();
  ASSERT_NO_THROW(fluid.add_heat(deep, 2.0));
  EXPECT_NEAR(fluid.energy().books().particles, 2.0, 1e-12);
  EXPECT_NEAR(fluid.energy().stored() - before, 2.0, 1e-9);
  ASSERT_NO_THROW(fluid.add_melt(deep, 1e-6));  // 1/6 of a cell: it displaces warmed gas
  EXPECT_NEAR(fluid.melt().mass() - melt_before, 1e-6, 1e-15);
  EXPECT_LT(fluid.energy().balance_error(), 1e-12);
  // the cell that took them is open and straight above the particle, in the top layer
  const double T = fluid.temperature_at(deep);
  EXPECT_GT(T, fs.properties.melt_temperature - 200);
  int i = 0, j = 0, k = 0;
  ASSERT_TRUE(fluid.grid().locate(deep, i, j, k));
  const std::size_t above = fluid.grid().index(i, j, fluid.grid().nz - 1);
  EXPECT_GT(fluid.energy().heat_capacity(above), 0);
  EXPECT_DOUBLE_EQ(fluid.energy().temperature(above), T);
  EXPECT_GT(fluid.melt().volume()[above], 0);
}

// Where a granule has been pressed into a part deeper than its radius (no contact reaches its
// centre there): a plane's half space and a cube's inside, by the depth to the surface.
TEST(FluidSystem, ASphereBuriedInAPartDeeperThanItsRadiusIsFound) {
  const auto mesh = cube(Vec3(0.012, -0.004, 0.004), Vec3(0.02, 0.004, 0.012));  // 8 mm
  const meltsim::geometry::SurfaceQuery query(mesh);
  fluid::FluidSolid block;
  block.query = &query, block.body_box = mesh.bounds(), block.wall = 7;
  fluid::FluidSolid floor;  // z < 2 mm is wall
  floor.axis = 2, floor.position = 0.002, floor.sign = 1, floor.wall = 3;
  const fluid::FluidSystem fluid(gas_in_cells_of_2mm(0.03), {block, floor});
  const auto at = [&](double x, double y, double z, double r) { return fluid.buried(Vec3(x, y, z), r); };
  // the cube's centre is 4 mm from its faces
  const auto deep = at(0.016, 0, 0.008, 1e-3);
  EXPECT_EQ(deep.solid, 0);
  EXPECT_EQ(deep.wall, 7u);
  EXPECT_NEAR(deep.depth, 4e-3, 1e-9);
  EXPECT_EQ(at(0.016, 0, 0.008, 4.5e-3).solid, -1);   // a contact still reaches it
  EXPECT_EQ(at(0.0125, 0, 0.008, 1e-3).solid, -1);    // 0.5 mm in: pushed back out by its contact
  EXPECT_EQ(at(0.025, 0, 0.008, 1e-3).solid, -1);     // outside
  const auto under = at(-0.01, 0.01, -0.002, 1e-3);   // 4 mm under the floor
  EXPECT_EQ(under.solid, 1);
  EXPECT_EQ(under.wall, 3u);
  EXPECT_NEAR(under.depth, 4e-3, 1e-12);
  EXPECT_EQ(at(-0.01, 0.01, 0.0015, 1e-3).solid, -1);  // 0.5 mm into the floor
}

// A toothed wheel (a star prism about z, 12 teeth between radii 8 and 10 mm): as it turns, only
// the cells by its teeth can open or close. Checked against the classification itself: a cell
// whose open fraction differs between any two of 24 poses (1.5 rad, three pitches) must be among swept_cells'; a wheel
// that turns with them follows its pose cell for cell; and the swept cells are a small part of
// the cylinder the wheel's bounds sweep (what was recomputed before).
TEST(FluidSystem, ATurningWheelChangesOnlyTheCellsByItsTeeth) {
  meltsim::geometry::TriangleMesh wheel;
  const int teeth = 12;
  const double z0 = 0.0041, z1 = 0.0119, r_in = 0.008, r_out = 0.010;
  for (const double z : {z0, z1}) {
    wheel.vertices.emplace_back(0, 0, z);  // the caps' fan centre
    for (int k = 0; k < 2 * teeth; ++k) {
      const double a = std::numbers::pi * k / teeth, r = k % 2 ? r_in : r_out;
      wheel.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  const std::uint32_t m = 2 * teeth + 1;  // vertices a cap
  for (std::uint32_t k = 0; k < 2 * teeth; ++k) {
    const std::uint32_t a = 1 + k, b = 1 + (k + 1) % (2 * teeth);
    wheel.triangles.push_back({0, b, a});              // bottom, facing -z
    wheel.triangles.push_back({m, m + a, m + b});      // top, facing +z
    wheel.triangles.push_back({a, b, m + b});          // side
    wheel.triangles.push_back({a, m + b, m + a});
  }
  ASSERT_GT(wheel.signed_volume(), 0);
  const meltsim::geometry::SurfaceQuery query(wheel);
  const fluid::FluidSettings fs = gas_in_cells_of_2mm(0.016);
  const auto swept = fluid::swept_cells(fs.grid, fs.subsamples, wheel, Vec3::Zero(), Vec3::UnitZ());
  dem::RigidMotion motion = dem::RigidMotion::rotate(Vec3::UnitZ(), Vec3::Zero(), 60.0);
  fluid::FluidSolid solid;
  solid.query = &query, solid.motion = &motion, solid.body_box = wheel.bounds();
  const std::vector<float> first = fluid::FluidSystem(fs, {solid}).open_fraction();
  std::vector<std::uint8_t> changed(first.size(), 0);
  fluid::FluidSolid with_mesh = solid;
  with_mesh.mesh = &wheel;
  fluid::FluidSystem turning(fs, {with_mesh});
  const dem::Particles none;
  for (int pose = 1; pose < 24; ++pose) {
    motion.advance(0.01, Vec3::Zero());  // 0.063 rad (the bounds' corners move 0.9 mm: recomputed)
    turning.couple(none, 0.01);
    const std::vector<float> now = fluid::FluidSystem(fs, {solid}).open_fraction();
    int differ = 0;
    for (std::size_t c = 0; c < now.size(); ++c) changed[c] |= now[c] != first[c], differ += turning.open_fraction()[c] != now[c];
    ASSERT_EQ(differ, 0) << "pose " << pose;
  }
  std::size_t n_changed = 0, n_swept = 0, missed = 0, n_cylinder = 0;
  const auto& g = fs.grid;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.index(i, j, k);
        const Vec3 centre = g.center(i, j, k);
        const double half = 0.5 * std::sqrt(3.0) * g.h;
        n_cylinder += centre.head<2>().norm() <= r_out + half && centre.z() >= z0 - half && centre.z() <= z1 + half;
        n_changed += changed[c], n_swept += swept[c], missed += changed[c] && !swept[c];
      }
  std::printf("cells: %zu change in 24 poses, %zu swept, %zu in the bounds' cylinder; %zu changed but not swept\n",
              n_changed, n_swept, n_cylinder, missed);
  EXPECT_EQ(missed, 0u);
  EXPECT_GT(n_changed, 0u);
  EXPECT_LT(n_swept, n_cylinder / 2);
}

// Gas between a hot and a cold wall (two opposite faces of the grid, along x, y and z in turn)
// reaches the linear profile of steady conduction, T = T1 + (T2 - T1) x / L at the cell centres,
// and carries k A (T1 - T2) / L.
TEST(FluidEnergy, SteadyConductionBetweenTwoWallsIsLinear) {
  for (int axis = 0; axis < 3; ++axis) {
    int n[3] = {8, 8, 8};  // 640 cells: the sub-steps run in parallel
    n[axis] = 10;
    const auto g = grid(n[0], n[1], n[2], 2e-3);
    fluid::FluidProperties props{1.0, 1000.0, 0.03, 750, 2000, 0.2, 418.15};
    fluid::FluidEnergy e(g, props, 300.0, 293.15);
    e.set_contents(std::vector<double>(g.cells(), g.cell_volume()), std::vector<double>(g.cells(), 0.0));
    const double T1 = 400, T2 = 300, L = 10 * g.h;
    const std::vector<int> wall_of(g.cells(), -1);
    const std::vector<double> wall_T = {T1, T2};
    std::array<int, 6> faces{-1, -1, -1, -1, -1, -1};  // the others adiabatic
    faces[2 * axis] = 0, faces[2 * axis + 1] = 1;       // low side: wall 0, high side: wall 1
    for (int s = 0; s < 400; ++s) e.conduct(0.1, wall_of, wall_T, faces);  // 40 s >> L^2 / alpha = 13 s
    const auto at = [&](int c) {
      int ijk[3] = {1, 1, 1};
      ijk[axis] = c;
      return g.index(ijk[0], ijk[1], ijk[2]);
    };
    double worst = 0;
    for (int i = 0; i < 10; ++i) {
      const double x = (i + 0.5) * g.h, exact = T1 + (T2 - T1) * x / L;
      worst = std::max(worst, std::abs(e.temperature(at(i)) - exact) / (T1 - T2));
    }
    // the heat through the middle face against k A (T1 - T2) / L
    const double A = 64 * g.h * g.h, q = props.gas_conductivity * A * (e.temperature(at(4)) - e.temperature(at(5))) / g.h;
    const double q_exact = props.gas_conductivity * A * (T1 - T2) / L;
    std::printf("steady conduction along %c: worst deviation from the linear profile %.2e of T1 - T2, flux %.6g W "
                "(exact %.6g W)\n", "xyz"[axis], worst, q, q_exact);
    EXPECT_LT(worst, 1e-6);
    EXPECT_NEAR(q / q_exact, 1.0, 1e-6);
    EXPECT_LT(e.balance_error(), 1e-10);
  }
}

// A sine between two walls at the same temperature decays as its mode does, exp(-lambda t): with the
// walls half a cell away the cells' equations are exactly those of a ghost cell mirrored through
// the wall, whose slowest mode is sin(pi x / L) with lambda = 4 alpha / h^2 sin^2(pi / 2N) (1 % of
// it from the continuous alpha pi^2 / L^2 at N = 10). The coupling intervals are 2x-20x the
// explicit limit, so the sub-steps' own error shows: it must stay below 1 %. Gas, then melt.
TEST(FluidEnergy, ASineBetweenTwoWallsDecaysAsItsMode) {
  for (const bool melt : {false, true}) {
    const int N = 10;
    const auto g = grid(N, 3, 3, 1e-3);
    fluid::FluidProperties props{1.0, 1000.0, 0.03, 750, 2000, 0.2, 418.15};
    const double alpha = melt ? 0.2 / (750 * 2000) : 0.03 / (1.0 * 1000), L = N * g.h, Tw = 400, A = 50;
    fluid::FluidEnergy e(g, props, Tw, 293.15);
    e.set_contents(std::vector<double>(g.cells(), g.cell_volume()),
                   std::vector<double>(g.cells(), melt ? g.cell_volume() : 0.0));
    const auto mode = [&](int i) { return std::sin(std::numbers::pi * (i + 0.5) / N); };
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < N; ++i) e.add_heat(g.index(i, j, k), e.heat_capacity(g.index(i, j, k)) * A * mode(i));
    const std::vector<int> wall_of(g.cells(), -1);
    const std::vector<double> wall_T = {Tw};
    const std::array<int, 6> faces{0, 0, -1, -1, -1, -1};
    const double lambda = 4 * alpha / (g.h * g.h) * std::pow(std::sin(std::numbers::pi / (2 * N)), 2);
    const double limit = g.h * g.h / (7 * alpha);  // C / sum G of a cell by a wall: 2 k h + 5 k h
    for (const double interval : {2 * limit, 20 * limit}) {
      fluid::FluidEnergy run = e;
      const int calls = int(std::ceil(1.0 / lambda / interval));  // about one e-folding
      for (int s = 0; s < calls; ++s) run.conduct(interval, wall_of, wall_T, faces);
      const double t = calls * interval, expected = std::exp(-lambda * t);
      const double continuous = std::exp(-alpha * std::pow(std::numbers::pi / L, 2) * t);
      double worst = 0;  // every cell against its share of the mode
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
          for (int i = 0; i < N; ++i)
            worst = std::max(worst, std::abs((run.temperature(g.index(i, j, k)) - Tw) / (A * mode(i)) - expected));
      std::printf("%s sine, coupling every %.3g s (%.0fx the explicit limit) to t = %.3g s: amplitude %.5f "
                  "(mode %.5f, continuous %.5f), worst cell off by %.2e\n", melt ? "melt" : "gas", interval,
                  interval / limit, t, (run.temperature(g.index(N / 2, 1, 1)) - Tw) / (A * mode(N / 2)), expected,
                  continuous, worst);
      EXPECT_LT(worst, 0.01 * expected);
      EXPECT_NEAR(expected / continuous, 1.0, 0.015);
      EXPECT_LT(run.balance_error(), 1e-10);
    }
  }
}

// One conduction step on a grid of mixed cells (gas and melt in any share, partly open, closed
// cells of two walls at other temperatures, an adiabatic one, hot and adiabatic grid faces) against
// the heat of each face summed on its own, as the model states it: between open cells the harmonic
// mean conductivity over h (times the face h^2, over the distance h), to a wall half a cell away 2 k h.
TEST(FluidEnergy, AConductionStepIsTheSumOfItsFacesFlows) {
  const auto g = grid(7, 6, 5, 1e-3);
  fluid::FluidProperties props{1.2, 1005.0, 0.026, 750, 2000, 0.2, 438.15};
  fluid::FluidEnergy e(g, props, 300.0, 293.15);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> room(g.cells()), melt(g.cells());
  std::vector<int> wall_of(g.cells(), -1);
  for (std::size_t c = 0; c < g.cells(); ++c) {
    const double r = u(rng);
    if (r < 0.2) {
      room[c] = 0, wall_of[c] = r < 0.08 ? 0 : r < 0.16 ? 1 : 2;  // closed: walls 0 and 1 hot, 2 adiabatic
    } else {
      room[c] = (0.5 + 0.5 * u(rng)) * g.cell_volume(), melt[c] = u(rng) < 0.3 ? 0.0 : u(rng) * room[c];
    }
  }
  e.set_contents(room, melt);
  // an uneven start: heat put into each open cell
  for (std::size_t c = 0; c < g.cells(); ++c)
    if (e.holds_fluid(c)) e.add_heat(c, e.heat_capacity(c) * 100 * u(rng));
  const std::vector<double> wall_T = {473.15, 403.15, std::nan("")};
  const std::array<int, 6> faces{0, -1, -1, 1, 2, -1};  // -x wall 0, +y wall 1, -z adiabatic wall 2
  const std::vector<double> before = e.temperature();
  const double walls_before = e.books().walls;

  const auto k = [&](std::size_t c) {
    const double a = std::clamp(melt[c] / room[c], 0.0, 1.0);
    return a * props.melt_conductivity + (1 - a) * props.gas_conductivity;
  };
  const double dt = 1e-5;  // below the explicit limit of the smallest cell: one sub-step
  std::vector<double> dH(g.cells(), 0.0);
  double from_walls = 0;
  for (int kk = 0; kk < g.nz; ++kk)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.index(i, j, kk);
        if (room[c] <= 0) continue;
        const int ijk[3] = {i, j, kk}, n[3] = {g.nx, g.ny, g.nz};
        for (int face = 0; face < 6; ++face) {
          int q[3] = {ijk[0], ijk[1], ijk[2]};
          q[face / 2] += face % 2 ? 1 : -1;
          double tw = std::nan("");
          if (q[face / 2] < 0 || q[face / 2] >= n[face / 2]) {
            tw = faces[face] >= 0 ? wall_T[faces[face]] : std::nan("");
          } else {
            const std::size_t m = g.index(q[0], q[1], q[2]);
            if (room[m] > 0) {
              dH[c] += 2 * k(c) * k(m) / (k(c) + k(m)) * g.h * (before[m] - before[c]) * dt;
              continue;
            }
            tw = wall_T[wall_of[m]];
          }
          if (std::isnan(tw)) continue;
          const double q_wall = 2 * k(c) * g.h * (tw - before[c]) * dt;
          dH[c] += q_wall, from_walls += q_wall;
        }
      }
  e.conduct(dt, wall_of, wall_T, faces);
  double worst = 0, largest = 0;
  int open = 0;
  for (std::size_t c = 0; c < g.cells(); ++c) {
    if (room[c] <= 0) {
      EXPECT_EQ(e.temperature(c), before[c]) << "closed cell " << c;
      continue;
    }
    ++open;
    const double expected = dH[c] / e.heat_capacity(c), got = e.temperature(c) - before[c];
    worst = std::max(worst, std::abs(got - expected)), largest = std::max(largest, std::abs(expected));
  }
  std::printf("conduction step: %d open cells, largest change %.3g K, worst deviation from the faces' sum %.2e K; "
              "from the walls %.6g J (faces' sum %.6g J)\n", open, largest, worst, e.books().walls - walls_before,
              from_walls);
  EXPECT_GT(largest, 1e-3);
  EXPECT_LT(worst, 1e-12 * largest + 1e-12);
  EXPECT_NEAR(e.books().walls - walls_before, from_walls, 1e-12 * std::abs(from_walls));
  EXPECT_LT(e.balance_error(), 1e-12);
}

// A whole run: 60 granules just below the melting temperature in hot gas, on hot walls, melt
// (a small latent heat, so it happens in 3 s); the melt goes to the grid and out through an outlet
// at the bottom; the books close: in the grid + out = melted, and the fluid's energy balances.
TEST(FluidRun, MeltBooksCloseOverAWholeMeltingRun) {
  const fs::path scene = fs::path(MELTSIM_SOURCE_DIR) / "examples/scenes/melting-box.json";
  const fs::path out = fs::temp_directory_path() / "meltsim_fluid_run";
  fs::remove_all(out);
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + out.string() + " --quiet --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = nlohmann::json::parse(slurp(out / "summary.json"));
  const auto& f = s["fluid"];
  std::printf("fluid run: melted %.6g g, in the grid %.6g g, out %.6g g, melt books %.2e, alpha max %.12f\n",
              f["melted_in_kg"].get<double>() * 1e3, f["melt_mass_kg"].get<double>() * 1e3,
              f["melt_out_kg"].get<double>() * 1e3, f["melt_balance_relative_error"].get<double>(),
              f["alpha_melt_max"].get<double>());
  // most of it melts (granules held by the melt's drag touch the hot walls less), and what the
  // particles' books melted went to the melt field
  const double molten = s["melted_mass_percent"].get<double>() / 100 * s["solid_mass_initial_kg"].get<double>();
  EXPECT_GT(molten, 0.5 * s["solid_mass_initial_kg"].get<double>());
  EXPECT_NEAR(f["melted_in_kg"].get<double>() / molten, 1.0, 1e-9);
  EXPECT_LT(f["melt_balance_relative_error"].get<double>(), 1e-10);
  EXPECT_GT(f["melt_out_kg"].get<double>(), 0.0);
  EXPECT_LT(f["melt_out_kg"].get<double>(), f["melted_in_kg"].get<double>());
  EXPECT_LE(f["alpha_melt_max"].get<double>(), 1 + 1e-8);
  std::printf("fluid energy: walls %.4g J, to the particles %.4g J, balance %.2e; gas at %.2f K on average\n",
              f["energy"]["from_walls_J"].get<double>(), -f["energy"]["from_particles_J"].get<double>(),
              f["energy"]["balance_relative_error"].get<double>(), f["temperature_mean_K"].get<double>());
  EXPECT_LT(f["energy"]["balance_relative_error"].get<double>(), 1e-9);
  EXPECT_LT(s["energy_balance_relative_error"].get<double>(), 1e-9);
  // the gas lies between the coldest (the granules at Tm) and the hottest (250 degC at the start) temperature
  EXPECT_GT(f["temperature_mean_K"].get<double>(), 418.0);
  EXPECT_LT(f["temperature_mean_K"].get<double>(), 523.15);
  EXPECT_TRUE(std::find(s["modules"].begin(), s["modules"].end(), "fluid") != s["modules"].end());
  EXPECT_TRUE(fs::exists(out / "vtk" / "fluid.pvd"));
  EXPECT_TRUE(fs::exists(out / "vtk" / "fluid_00000.vti"));
  // timeseries.csv: melt_out_kg and melt_volume_m3 come from the field
  const std::string csv = slurp(out / "timeseries.csv");
  const auto last = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
  std::vector<double> v;
  std::stringstream ss(last);
  for (std::string x; std::getline(ss, x, ',');) v.push_back(std::stod(x));
  EXPECT_NEAR(v[16], f["melt_out_kg"].get<double>(), 1e-12);
  EXPECT_NEAR(v[15] * 753, f["melt_mass_kg"].get<double>(), 1e-9);
  // the kinetic energy the drag took (timeseries drag_work_J) is the drag heat: the granules' (and
  // the fluid's, of granules that melted away before it was collected)
  const double drag_heat = f["energy"]["drag_heat_J"].get<double>() + f["energy"]["drag_heat_to_particles_J"].get<double>();
  std::printf("drag: work on the granules %.4g J, heat %.4g J (%.4g J into the granules)\n", v[21], drag_heat,
              f["energy"]["drag_heat_to_particles_J"].get<double>());
  EXPECT_LT(v[21], 0.0);
  EXPECT_NEAR(drag_heat / -v[21], 1.0, 1e-9);

  // run.h5 + run.xmf: every dataset the XDMF file names exists in run.h5 with the dimensions it states
  ASSERT_TRUE(fs::exists(out / "run.h5"));
  EXPECT_FALSE(fs::exists(out / "run.h5.part"));
  const std::string xmf = slurp(out / "run.xmf");
  const hid_t h5 = H5Fopen((out / "run.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(h5, 0);
  int datasets = 0;
  for (std::size_t at = 0; (at = xmf.find("<DataItem Dimensions=\"", at)) != std::string::npos; ++at) {
    const std::size_t d0 = at + 22, d1 = xmf.find('"', d0);
    const std::size_t body = xmf.find('>', d1) + 1, end = xmf.find("</DataItem>", body);
    const std::string dims = xmf.substr(d0, d1 - d0), text = xmf.substr(body, end - body);
    if (text.rfind("run.h5:", 0) != 0) continue;
    const hid_t set = H5Dopen2(h5, text.substr(7).c_str(), H5P_DEFAULT);
    ASSERT_GE(set, 0) << text;
    const hid_t space = H5Dget_space(set);
    hsize_t shape[3] = {0, 0, 0};
    const int rank = H5Sget_simple_extent_dims(space, shape, nullptr);
    std::string got;
    for (int r = 0; r < rank; ++r) got += (r ? " " : "") + std::to_string(shape[r]);
    EXPECT_EQ(got, dims) << text;
    H5Sclose(space);
    H5Dclose(set);
    ++datasets;
  }
  H5Fclose(h5);
  EXPECT_EQ(datasets, 8 * 7);  // 7 snapshots, particles (4) and fluid (4) each
}

// Gidaspow's drag against its formulas written out here, and its limits.
TEST(Drag, GidaspowFollowsErgunAndWenYu) {
  const auto drag = fluid::make_drag_model("gidaspow");
  const double d = 3.5e-3, rho = 753, mu = 1000, vp = std::numbers::pi / 6 * d * d * d;
  // Ergun at eps = 0.5, u = 0.01 m/s
  const double ergun = 150 * 0.25 * mu / (0.5 * d * d) + 1.75 * 0.5 * rho * 0.01 / d;
  EXPECT_NEAR(drag->beta({0.5, rho, mu, d, 0.01}) / ergun, 1.0, 1e-12);
  // Stokes: 3 pi mu d eps^-2.65 as Re -> 0
  EXPECT_NEAR(drag->coefficient({0.95, rho, mu, d, 1e-9}) / (3 * std::numbers::pi * mu * d * std::pow(0.95, -2.65)), 1.0, 1e-6);
  // Wen-Yu at Re = 100 (air, fast): Cd = 24 / Re (1 + 0.15 Re^0.687)
  const double rho_a = 1.2, mu_a = 1.8e-5, eps = 0.9, u = 100 * mu_a / (eps * rho_a * d);
  const double cd = 24.0 / 100 * (1 + 0.15 * std::pow(100.0, 0.687));
  EXPECT_NEAR(drag->beta({eps, rho_a, mu_a, d, u}) / (0.75 * cd * eps * (1 - eps) * rho_a * u / d * std::pow(eps, -2.65)), 1.0, 1e-12);
  // Re above 1000: Cd = 0.44
  const double u2 = 5000 * mu_a / (eps * rho_a * d);
  EXPECT_NEAR(drag->coefficient({eps, rho_a, mu_a, d, u2}) / (vp * 0.75 * 0.44 * eps * rho_a * u2 / d * std::pow(eps, -2.65)), 1.0, 1e-12);
  EXPECT_EQ(fluid::make_drag_model("none")->coefficient({0.5, rho, mu, d, 1}), 0.0);
  try {
    fluid::make_drag_model("stokes");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Unknown drag model 'stokes'. Valid: gidaspow, none");
  }
}

// A granule in melt at rest sinks at the Stokes velocity with Gidaspow's void fraction correction:
// v = (rho_p - rho_l) g d^2 / (18 mu) eps^2.65, eps = 1 - V_p / V_cell (one particle at the centre
// of an 8 mm cell, Wen-Yu branch, Re ~ 1e-8). The drag is integrated implicitly: its relaxation
// time (0.6 us) is far below the time step.
TEST(FluidRun, ASphereSinksInMeltAtTheStokesVelocity) {
  const double d = 3.5e-3, rho_p = 900, rho_l = 753, mu = 1000, g = 9.81, h = 8e-3;
  const double vp = std::numbers::pi / 6 * d * d * d, eps = 1 - vp / (h * h * h);
  const double v_stokes = (rho_p - rho_l) * g * d * d / (18 * mu), expected = v_stokes * std::pow(eps, 2.65);
  const auto scene = scene_file("stokes.json", R"({
    "geometry": {"kind": "box", "size": ["24 mm", "24 mm", "48 mm"]},
    "particles": {"list": [{"position": ["12 mm", "12 mm", "20 mm"]}], "diameter": "3.5 mm", "temperature": "20 degC"},
    "physics": {"heat": false, "melting": {"enabled": false},
                "fluid": {"mode": "static", "cell_size": "8 mm", "initial": [{"box": [[0, 0, 0], ["24 mm", "24 mm", "32 mm"]]}]}},
    "numerics": {"end_time": "0.002 s", "coupling_interval": 10},
    "output": {"interval": "0.001 s", "vtk": false}
  })");
  const fs::path out = fs::temp_directory_path() / "meltsim_stokes_run";
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + out.string() + " --quiet --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = slurp(out / "particles_final.csv");
  std::stringstream ss(csv.substr(csv.find('\n') + 1));
  std::vector<double> v;
  for (std::string x; std::getline(ss, x, ',');) v.push_back(std::stod(x));
  const double vz = v[6];
  std::printf("sinking in melt: vz = %.6g m/s, Stokes x eps^2.65 = %.6g m/s (Stokes %.6g, eps %.4f): %+.2e\n", vz, -expected,
              -v_stokes, eps, -vz / expected - 1);
  EXPECT_NEAR(-vz / expected, 1.0, 0.05);
  // The energy books at the terminal velocity: the weight less buoyancy works against the drag
  // alone, W_g = 1/2 m v^2 + drag heat, so the mechanical book's remainder is zero (the drag heat
  // as the drag force's power; the kinetic energy each implicit kick removes would give
  // 1 + h r / 2 times the work, 1.4 here). Exact per step at the terminal velocity; the start from
  // rest leaves a one-off 3e-16 J, so over 20 ms, not 2.
  const auto longer = meltsim::test::run("run " + scene.string() + " --out " + out.string() +
                                         " --quiet --threads 1 --set numerics.end_time=0.02");
  ASSERT_EQ(longer.exit_code, 0) << longer.output;
  const auto sum = nlohmann::json::parse(slurp(out / "summary.json"));
  const auto& m = sum["mechanical_energy"];
  std::printf("sinking in melt: weight less buoyancy %.6g J, kinetic %.3g J, drag %.6g J, remainder %.2e J\n",
              m["gravity_work_J"].get<double>(), m["kinetic_J"].get<double>(), m["drag_work_J"].get<double>(),
              m["residual_J"].get<double>());
  EXPECT_GT(m["gravity_work_J"].get<double>(), 0.0);
  EXPECT_NEAR(m["residual_J"].get<double>() / m["gravity_work_J"].get<double>(), 0.0, 1e-3);
  // in air the same granule falls freely but for the air's buoyancy (0.09 %) and a little drag
  const auto air = meltsim::test::run("run " + scene.string() + " --out " + out.string() +
                                      " --quiet --threads 1 --set physics.fluid.initial=[]");
  ASSERT_EQ(air.exit_code, 0) << air.output;
  const std::string csv2 = slurp(out / "particles_final.csv");
  std::stringstream s2(csv2.substr(csv2.find('\n') + 1));
  v.clear();
  for (std::string x; std::getline(s2, x, ',');) v.push_back(std::stod(x));
  const double falling = -g * (1 - 0.8 / rho_p) * 0.002;
  std::printf("falling in air: vz = %.6g m/s, g (1 - rho_air / rho_p) t = %.6g m/s\n", v[6], falling);
  EXPECT_NEAR(v[6] / falling, 1.0, 5e-4);
  EXPECT_GT(v[6], falling);  // the drag slows it
}

namespace {
void expect_bad_input(const std::string& args, const std::string& key) {
  const auto r = meltsim::test::run(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_EQ(r.lines(), 1) << r.output;
  EXPECT_NE(r.output.find(key), std::string::npos) << "expected '" << key << "' in: " << r.output;
}
}  // namespace

TEST(FluidRun, BadFluidInput) {
  const auto scene = scene_file("bad.json", R"({
    "geometry": {"kind": "box", "size": ["20 mm", "20 mm", "20 mm"]},
    "particles": {"fill": {"count": 10}, "diameter": "3.5 mm"},
    "physics": {"fluid": {"mode": "static", "cell_size": "4 mm"}}
  })");
  const std::string run = "run " + scene.string() + " --out /tmp/meltsim_fluid_bad ";
  expect_bad_input(run + "--set physics.fluid.cell_size=0.003", "physics.fluid.cell_size");
  const fs::path outlet = scene_file("outlet.json", R"({
    "geometry": {"kind": "box", "size": ["20 mm", "20 mm", "20 mm"]},
    "particles": {"fill": {"count": 10}, "diameter": "3.5 mm"},
    "physics": {"fluid": {"mode": "static", "outlets": [{"box": [[0.1, 0.1, 0.1], [0.2, 0.2, 0.2]]}]}}
  })");
  expect_bad_input("run " + outlet.string() + " --out /tmp/meltsim_fluid_bad", "physics.fluid.outlets[0].box");
  // a part that fills the domain but for a slab thinner than half a cell leaves no open cell
  std::ofstream(meltsim::test::test_folder("meltsim_fluid_test") / "block.stl") << [] {
    std::string s = "solid b\n";
    const double v[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {-1, -1, 0.48}, {1, -1, 0.48}, {1, 1, 0.48}, {-1, 1, 0.48}};
    const int t[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                          {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    for (const auto& f : t) {
      s += "facet normal 0 0 0\nouter loop\n";
      for (int k : f) s += "vertex " + std::to_string(v[k][0]) + " " + std::to_string(v[k][1]) + " " + std::to_string(v[k][2]) + "\n";
      s += "endloop\nendfacet\n";
    }
    return s + "endsolid b\n";
  }();
  const fs::path blocked = scene_file("blocked.json", R"({
    "geometry": {"kind": "stl", "parts": [{"file": "block.stl"}], "domain": {"box": [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]]}},
    "particles": {"list": [{"position": [0, 0, 0.49]}], "diameter": "3.5 mm"},
    "physics": {"fluid": {"mode": "static", "cell_size": "0.1 m"}}
  })");
  expect_bad_input("run " + blocked.string() + " --out /tmp/meltsim_fluid_bad", "physics.fluid");
}
