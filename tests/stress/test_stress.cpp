// The stability stress suite, as data (cases.json), replayed by this one driver: every case runs
// `meltsim run` and either completes with every check holding, or stops early with a diagnostic
// that names what blew up, when, and the likely cause. Never silent garbage.
//
// Built twice: stress_short (the cases marked "short", in the default tests) and stress_long (all
// cases, with the bases' longer end times; label slow). Run directly with MELTSIM_STRESS_TABLE=FILE,
// the binary also writes the table of what holds where (scripts/stress writes docs/stress.md).
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

#ifdef MELTSIM_STRESS_LONG
constexpr bool kLong = true;
#else
constexpr bool kLong = false;
#endif

const json& suite() {
  static const json all =
      json::parse(meltsim::test::slurp(fs::path(MELTSIM_SOURCE_DIR) / "tests/stress/cases.json"));
  return all;
}

std::vector<std::string> case_names() {
  std::vector<std::string> names;
  for (const auto& c : suite()["cases"])
    if (kLong || c.value("short", false)) names.push_back(c["name"]);
  return names;
}

const json& find_case(const std::string& name) {
  for (const auto& c : suite()["cases"])
    if (c["name"] == name) return c;
  throw std::runtime_error("no case " + name);
}

std::string quoted(const std::string& s) {  // for the shell, in single quotes
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Every field of a CSV file (after its header) parses as a finite number.
bool all_finite(const fs::path& csv, std::string& bad) {
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) return true;
  for (int row = 2; std::getline(in, line); ++row) {
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) {
      char* end = nullptr;
      const double v = std::strtod(x.c_str(), &end);
      if (end == x.c_str() || !std::isfinite(v)) {
        bad = csv.filename().string() + " row " + std::to_string(row) + ": '" + x + "'";
        return false;
      }
    }
  }
  return true;
}

// Where every particle that is still in the run must be: inside the walls.
std::string through_a_wall(const fs::path& out, const json& scene) {
  auto columns = meltsim::test::read_csv(out / "particles_final.csv");
  const auto &xs = columns["x"], &ys = columns["y"], &zs = columns["z"], &ds = columns["diameter"];
  const json& g = scene["geometry"];
  char buf[300];
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double x = xs[i], y = ys[i], z = zs[i], rad = ds[i] / 2;
    if (g["kind"] == "box") {
      // the centre stays inside every closed face (an overlap deeper than the radius is a pass)
      const double p[3] = {x, y, z};
      const char* faces[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
      for (int f = 0; f < 6; ++f) {
        bool open = false;
        for (const auto& o : g["walls"]["open"]) open = open || o == faces[f];
        const double lo = g["origin"][f / 2], hi = lo + g["size"][f / 2].get<double>();
        if (!open && (f % 2 ? p[f / 2] > hi : p[f / 2] < lo)) {
          std::snprintf(buf, sizeof buf, "a particle at (%.4g, %.4g, %.4g) mm is beyond wall %s", x * 1e3, y * 1e3,
                        z * 1e3, faces[f]);
          return buf;
        }
      }
    } else if (g["kind"] == "melting_apparatus") {
      // above the groove bottoms, and in the channel unless in a groove (the way out under a wall,
      // lost_known: removed once past the domain's margin)
      const double R = g["ring"]["diameter"].get<double>() / 2, depth = g["ring"]["grooves"]["depth"];
      const double X = g["prechamber"]["depth"].get<double>() / 2, Y = g["prechamber"]["width"].get<double>() / 2;
      const double from_axis = std::hypot(y, z + R);
      const bool in_channel = std::abs(x) <= X + rad && std::abs(y) <= Y + rad, in_groove = from_axis < R;
      if (from_axis < R - depth || (!in_channel && !in_groove)) {
        std::snprintf(buf, sizeof buf, "a particle at (%.4g, %.4g, %.4g) mm is outside the channel", x * 1e3, y * 1e3,
                      z * 1e3);
        return buf;
      }
    }
  }
  return "";
}

struct Outcome {
  std::string name, dimension, verdict, detail;
  double simulated = 0, wall = 0, molten = 0, energy = 0, created = 0, mass = 0;
  long lost = 0;
};
std::vector<Outcome>& outcomes() {
  static std::vector<Outcome> all;
  return all;
}

std::string fmt_number(double v, const char* f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Writes the table of what holds where (Markdown) to MELTSIM_STRESS_TABLE, if set.
class TableWriter : public ::testing::Environment {
 public:
  void TearDown() override {
    const char* file = std::getenv("MELTSIM_STRESS_TABLE");
    if (!file || outcomes().empty()) return;
    std::ofstream t(file);
    t << "| case | dimension | outcome | simulated [s] | wall [s] | molten [%] | heat books | mechanical energy "
         "created [% of turnover] | mass books | lost | detail |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& o : outcomes())
      t << "| " << o.name << " | " << o.dimension << " | " << o.verdict << " | " << fmt_number(o.simulated, "%.3g")
        << " | " << fmt_number(o.wall, "%.1f") << " | " << fmt_number(o.molten, "%.3g") << " | "
        << fmt_number(o.energy, "%.1e") << " | " << fmt_number(o.created, "%.2g") << " | "
        << fmt_number(o.mass, "%.1e") << " | " << o.lost << " | " << o.detail << " |\n";
  }
};

class Stress : public ::testing::TestWithParam<std::string> {};

TEST_P(Stress, CompletesWithTheBooksClosedOrStopsWithADiagnostic) {
  const json& c = find_case(GetParam());
  const json& base = suite()["bases"][c["base"].get<std::string>()];
  const json& bounds = suite()["bounds"];
  const fs::path out = fs::temp_directory_path() / ((kLong ? "meltsim_stress_long_" : "meltsim_stress_") + GetParam());
  fs::remove_all(out);
  std::string args = "run " + meltsim::test::source(base["scene"]) + " --out " + out.string() + " --quiet --threads 1";
  for (const auto& s : base["set"]) args += " --set " + quoted(s);
  if (kLong)
    for (const auto& s : base["long_set"]) args += " --set " + quoted(s);
  for (const auto& s : c["set"]) args += " --set " + quoted(s);
  const auto r = meltsim::test::run(args);

  Outcome o{GetParam(), c["dimension"].get<std::string>()};
  ASSERT_TRUE(fs::exists(out / "summary.json")) << args << "\n" << r.output;
  const json s = json::parse(meltsim::test::slurp(out / "summary.json"));
  o.simulated = s["simulated_time_s"], o.wall = s["wall_time_s"], o.molten = s["molten_mass_percent"];
  o.energy = s["energy_balance_relative_error"], o.lost = s["particles_lost"];
  const json& m = s["mechanical_energy"];
  const double turnover = m["initial_kinetic_J"].get<double>() + m["initial_elastic_J"].get<double>() +
                          std::abs(m["gravity_work_J"].get<double>()) +
                          std::abs(m["wall_work_J"].get<double>()) + std::abs(m["drag_work_J"].get<double>()) +
                          m["dissipated_J"].get<double>();
  o.created = turnover > 0 ? std::max(0.0, -100 * m["residual_J"].get<double>() / turnover) : 0.0;
  const double initial = s["solid_mass_initial_kg"], lost_mass = s["lost_mass_kg"];
  const double molten = s["melted_mass_percent"].get<double>() / 100 * initial;  // melted, not lost
  o.mass = std::abs(s["solid_mass_final_kg"].get<double>() + molten + lost_mass - initial) / initial;
  if (s.contains("fluid"))
    o.mass = std::max(o.mass, std::abs(s["fluid"]["melted_in_kg"].get<double>() - molten) / initial);

  // No NaN or Inf reaches the outputs, whatever the outcome.
  std::string bad;
  EXPECT_TRUE(all_finite(out / "timeseries.csv", bad)) << bad;
  if (fs::exists(out / "particles_final.csv")) EXPECT_TRUE(all_finite(out / "particles_final.csv", bad)) << bad;

  if (s["status"] == "failed") {
    const std::string reason = s["reason"];
    o.verdict = "stopped";
    o.detail = reason.substr(0, reason.find(';'));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_EQ(reason.rfind("numerical blow-up:", 0), 0u) << reason;
    EXPECT_NE(reason.find("likely cause"), std::string::npos) << reason;
    if (reason.find("created by the time integration") != std::string::npos)  // and where it shows
      EXPECT_NE(reason.find("; the fastest particle then: "), std::string::npos) << reason;
    EXPECT_NE(r.output.find(reason.substr(0, 40)), std::string::npos) << "the diagnostic is not on the console";
  } else {
    o.verdict = "holds";
    EXPECT_NE(c.value("expect", ""), "stop") << "the case should have stopped";
    EXPECT_EQ(s["status"], "ok") << r.output;
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_LE(o.energy, bounds["energy_balance_relative_error"].get<double>());
    if (s.contains("fluid")) {
      EXPECT_LE(s["fluid"]["energy"]["balance_relative_error"].get<double>(), bounds["energy_balance_relative_error"].get<double>());
      EXPECT_LE(s["fluid"]["melt_balance_relative_error"].get<double>(), bounds["melt_balance_relative_error"].get<double>());
    }
    EXPECT_LE(o.mass, bounds["mass_balance_relative_error"].get<double>());
    const std::string wall = through_a_wall(out, json::parse(meltsim::test::slurp(out / "scene.resolved.json")));
    EXPECT_EQ(wall, "");
    if (o.lost > 0) {
      o.detail = c.value("lost_known", base.value("lost_known", ""));
      EXPECT_NE(o.detail, "") << o.lost << " particles left the domain";
    }
    if (!wall.empty()) o.verdict = "FAILS", o.detail = wall;
  }
  if (::testing::Test::HasFailure()) o.verdict = "FAILS";
  std::printf("%s: %s, %.3g s simulated in %.1f s, molten %.3g %%, heat books %.1e, mechanical energy created %.2g %% "
              "of the turnover, mass books %.1e, %ld lost%s%s\n",
              o.name.c_str(), o.verdict.c_str(), o.simulated, o.wall, o.molten, o.energy, o.created, o.mass, o.lost,
              o.detail.empty() ? "" : ": ", o.detail.c_str());
  outcomes().push_back(o);
}

INSTANTIATE_TEST_SUITE_P(Cases, Stress, ::testing::ValuesIn(case_names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::AddGlobalTestEnvironment(new TableWriter);
  return RUN_ALL_TESTS();
}
