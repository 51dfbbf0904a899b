// The shipped apparatus scene end to end, shortened for CI: every mechanism of the melting
// apparatus acts and shows in the outputs — the stamp presses the bed to its force, the ring turns
// at its speed, the walls heat the granules, granules melt, and the melt is transported in the
// fluid grid — with the books closed. To melt within 1 s of process time the bed is 4 g (198
// granules, two to three layers) under a stamp that starts 25 mm above the ring, the granules start
// at 143 degC (2 K below melting); everything else is examples/scenes/apparatus.json.
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <nlohmann/json.hpp>

#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;

namespace {

// The ring's rotation about x (rad) in a parts multiblock, from its file's `transform`.
double ring_angle(const fs::path& vtk, const std::string& vtm) {
  const std::string text = meltsim::test::slurp(vtk / vtm);
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(R"re(name="ring" file="([^"]+)")re"))) return NAN;
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((vtk / m[1].str()).string().c_str());
  reader->Update();
  vtkDataArray* t = reader->GetOutput()->GetFieldData()->GetArray("transform");
  if (!t) return NAN;
  double T[16];
  t->GetTuple(0, T);
  return std::atan2(T[9], T[5]);  // row-major: R(2,1), R(1,1)
}
}  // namespace

// Once with the parts' triangles, once with their exact surfaces (geometry.mesh.wall_contacts).
class ApparatusRun : public ::testing::TestWithParam<std::string> {};

TEST_P(ApparatusRun, StampRingHeatMeltingAndMeltTransportAllAct) {
  const fs::path out = fs::temp_directory_path() / ("meltsim_apparatus_run_" + GetParam());
  fs::remove_all(out);
  const std::string scene = std::string(MELTSIM_SOURCE_DIR) + "/examples/scenes/apparatus.json";
  const auto r = meltsim::test::run("run " + scene + " --out " + out.string() + " --quiet --threads 1" +
                                    " --set geometry.mesh.wall_contacts=" + GetParam() +
                                    " --set \"particles.fill.mass=4 g\" --set \"particles.temperature=143 degC\"" +
                                    " --set \"geometry.stamp.position=25 mm\" --set \"numerics.settle_time=0.1 s\"" +
                                    " --set numerics.end_time=1.0 --set \"output.interval=0.1 s\" --set output.images=false");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = nlohmann::json::parse(meltsim::test::slurp(out / "summary.json"));
  const auto ts = meltsim::test::read_csv(out / "timeseries.csv");
  ASSERT_EQ(s["status"], "ok");
  const auto& force = ts.at("stamp_force_N");
  std::printf("stamp %.1f -> %.1f N; mean T %.3f -> %.3f K; molten %.3f %%, melted %.3f %% (onset %.3f s, %.3g g/min); "
              "melt moved %.3g g, in the grid %.3g g; ring heat %.3g J\n",
              force.front(), force.back(), ts.at("mean_temperature_K").front(), ts.at("mean_temperature_K").back(),
              s["molten_mass_percent"].get<double>(), s["melted_mass_percent"].get<double>(), s["melting_onset_s"].get<double>(),
              s["melting_rate_g_per_min"].get<double>(), s["fluid"]["melt_moved_kg"].get<double>() * 1e3,
              s["fluid"]["melt_mass_kg"].get<double>() * 1e3, s["heat_by_part"]["ring"]["conduction_J"].get<double>());

  // the stamp: from no contact to its force
  EXPECT_EQ(force.front(), 0.0);
  EXPECT_NEAR(force.back(), 1000.0, 50.0);
  EXPECT_LT(ts.at("stamp_position_m").back(), 0.010);  // it came down from 25 mm onto the bed

  // the ring: turned at 3 rpm between the first and the last snapshot
  const auto frames = meltsim::test::slurp(out / "vtk" / "parts.pvd");
  std::vector<std::pair<double, std::string>> list;
  const std::regex entry(R"re(timestep="([^"]+)"[^>]*file="([^"]+)")re");
  for (auto it = std::sregex_iterator(frames.begin(), frames.end(), entry); it != std::sregex_iterator(); ++it)
    list.emplace_back(std::stod((*it)[1].str()), (*it)[2].str());
  ASSERT_GE(list.size(), 5u);
  const double turned = ring_angle(out / "vtk", list.back().second) - ring_angle(out / "vtk", list.front().second);
  const double omega = 3 * 2 * M_PI / 60;
  EXPECT_NEAR(std::abs(turned), omega * (list.back().first - list.front().first), 1e-3);

  // heating: the ring conducts into the granules, their mean temperature rises
  EXPECT_GT(s["heat_by_part"]["ring"]["conduction_J"].get<double>(), 0.1);
  EXPECT_GT(ts.at("mean_temperature_K").back(), ts.at("mean_temperature_K").front() + 0.1);
  EXPECT_GT(ts.at("heat_walls_J").back(), 0.1);

  // melting: an onset, molten mass that grows
  ASSERT_TRUE(s["melting_onset_s"].is_number());
  // (0.38 % measured; 4.8 % before the drag's heat was booked as its power: most of that was heat
  // from nothing, the mechanical energy book below found it)
  // What melted (melted_mass_percent), not the solid the grooves carry out, which
  // molten_mass_percent counts as well (shared/SCENE.md: 1 - m / m_total, m the solid left).
  const auto& melted = ts.at("melted_mass_percent");
  EXPECT_GT(s["melted_mass_percent"].get<double>(), 0.1);
  EXPECT_GT(melted.back(), melted[melted.size() / 2]);
  // the mass books: molten = melted + lost, in the summary, in every row and in the rates
  const double m0 = s["solid_mass_initial_kg"].get<double>();
  EXPECT_NEAR(s["molten_mass_percent"].get<double>(),
              s["melted_mass_percent"].get<double>() + 100 * s["lost_mass_kg"].get<double>() / m0, 1e-9);
  for (std::size_t i = 0; i < melted.size(); ++i) {
    EXPECT_NEAR(ts.at("molten_mass_percent")[i], melted[i] + 100 * ts.at("lost_mass_kg")[i] / m0, 1e-6) << i;
    EXPECT_NEAR(100 - ts.at("molten_mass_percent")[i], 100 * ts.at("solid_mass_kg")[i] / m0, 1e-6) << i;
  }
  EXPECT_NEAR(s["melting_rate_g_per_min"].get<double>(),
              s["melted_rate_g_per_min"].get<double>() + s["lost_rate_g_per_min"].get<double>(),
              1e-9 * std::abs(s["melting_rate_g_per_min"].get<double>()) + 1e-12);
  EXPECT_GT(s["melted_rate_g_per_min"].get<double>(), 0.0);

  // the melt in the fluid grid, moved between cells (spilled, pushed by granules and the ring)
  const auto& f = s["fluid"];
  EXPECT_GT(f["melt_mass_kg"].get<double>(), 0.0);
  EXPECT_GT(f["melt_moved_kg"].get<double>(), 0.0);
  EXPECT_GT(ts.at("melt_volume_m3").back(), 0.0);

  // the books
  EXPECT_LT(s["energy_balance_relative_error"].get<double>(), 1e-9);
  EXPECT_LT(f["melt_balance_relative_error"].get<double>(), 1e-12);
  EXPECT_LT(f["energy"]["balance_relative_error"].get<double>(), 1e-9);
  // mechanical: the contacts and the drag dissipated no more than the ring, the stamp and gravity put
  // in (the remainder is the elastic energy the pressed bed stores, >= 0)
  const auto& m = s["mechanical_energy"];
  std::printf("mechanical: walls %.4g J, gravity %.3g J, drag %.4g J, dissipated %.4g J, remainder %.3g J\n",
              m["wall_work_J"].get<double>(), m["gravity_work_J"].get<double>(), m["drag_work_J"].get<double>(),
              m["dissipated_J"].get<double>(), m["residual_J"].get<double>());
  EXPECT_GT(m["wall_work_J"].get<double>(), 1.0);
  EXPECT_GT(m["residual_J"].get<double>(), -0.01 * m["wall_work_J"].get<double>());
}

INSTANTIATE_TEST_SUITE_P(WallContacts, ApparatusRun, ::testing::Values("triangles", "exact"));
