// `meltsim study` (issue 7): a two-case study of a tiny melting box runs, resumes (only a deleted
// case reruns), gives the same results.csv under mpirun, exports a Slurm array whose tasks run one
// case each, and rejects bad input with exit 2 before any case runs.
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

using meltsim::test::run;
using meltsim::test::slurp;
namespace fs = std::filesystem;

namespace {
// 30 granules just below the melting temperature in hot gas: partly melted after 0.3 s, each case
// in a fraction of a second on one thread.
const char* kScene = R"({
  "name": "tiny-melt",
  "geometry": {"kind": "box", "size": ["20 mm", "20 mm", "20 mm"], "walls": {"temperature": "200 degC"}},
  "particles": {"fill": {"count": 30}, "diameter": "3.5 mm", "temperature": "144.9 degC", "seed": 3},
  "material": {"base": "pp-moplen-rp210g", "latent_heat": "40 kJ/kg"},
  "physics": {"contact": {"youngs_modulus": "1e7 Pa"},
              "heat": {"convection": {"model": "fixed", "h": 400, "fluid_temperature": "250 degC"}},
              "melting": {"shells": 3, "r_min": 0.3},
              "fluid": {"enabled": false}},
  "numerics": {"settle_time": "0.02 s", "end_time": "0.3 s", "thermal_interval": 10},
  "output": {"interval": "0.1 s", "vtk": false, "hdf5": false}
})";

const char* kStudy = R"({"name": "gas", "scene": "scene.json",
  "grid": {"physics.heat.convection.fluid_temperature": ["200 degC", "250 degC"]}})";

// A study folder of its own per test: ctest runs them in parallel.
struct StudyFiles {
  fs::path dir, study, out;
  StudyFiles(const std::string& name, const std::string& study_text, const std::string& scene_text = kScene) {
    dir = fs::temp_directory_path() / ("meltsim_study_" + name);
    fs::remove_all(dir);
    meltsim::test::write_file(dir.filename().string(), "scene.json", scene_text);
    study = meltsim::test::write_file(dir.filename().string(), "study.json", study_text);
    out = dir / "out";
  }
};

std::vector<std::vector<std::string>> csv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(slurp(file));
  for (std::string line; std::getline(in, line);) {
    rows.emplace_back();
    std::stringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) rows.back().push_back(c);
    if (!line.empty() && line.back() == ',') rows.back().emplace_back();
  }
  return rows;
}

// All columns but wall_time_s (the last).
std::vector<std::vector<std::string>> without_wall_time(std::vector<std::vector<std::string>> rows) {
  if (rows.empty()) return rows;
  const auto at = std::find(rows[0].begin(), rows[0].end(), "wall_time_s") - rows[0].begin();
  for (auto& r : rows)
    if (std::size_t(at) < r.size()) r.erase(r.begin() + at);
  return rows;
}

void expect_bad_study(const std::string& name, const std::string& study_text, const std::string& key,
                      const std::string& scene_text = kScene) {
  const StudyFiles f(name, study_text, scene_text);
  const auto r = run("study " + f.study.string() + " --out " + f.out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.lines(), 1) << r.output;
  EXPECT_NE(r.output.find(key), std::string::npos) << "expected '" << key << "' in: " << r.output;
  EXPECT_FALSE(fs::exists(f.out)) << "nothing may run or be written on bad input";
}
}  // namespace

TEST(StudyCommand, TwoCasesRunThenOnlyTheDeletedOneReruns) {
  const StudyFiles f("resume", kStudy);
  const std::string cmd = "study " + f.study.string() + " --out " + f.out.string() + " --jobs 2 --threads 1";
  const auto first = run(cmd);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto rows = csv(f.out / "results.csv");
  ASSERT_EQ(rows.size(), 3u) << slurp(f.out / "results.csv");
  EXPECT_EQ(rows[0], (std::vector<std::string>{"case", "physics.heat.convection.fluid_temperature", "status",
                                               "melting_rate_g_per_min", "melting_onset_s", "molten_mass_percent",
                                               "wall_time_s", "melted_rate_g_per_min", "lost_rate_g_per_min"}));
  EXPECT_EQ(rows[1][0], "fluid_temperature-200degC");
  EXPECT_EQ(rows[2][0], "fluid_temperature-250degC");
  EXPECT_EQ(rows[1][1], "200 degC");
  for (int i : {1, 2}) {
    EXPECT_EQ(rows[i][2], "ok");
    EXPECT_GT(std::stod(rows[i][3]), 0) << "melting rate";
    ASSERT_FALSE(rows[i][4].empty()) << "melting_onset_s: the runs melt";
    EXPECT_GT(std::stod(rows[i][4]), 0) << "onset";
    EXPECT_LT(std::stod(rows[i][4]), 0.3) << "onset";
    EXPECT_GT(std::stod(rows[i][5]), 0) << "molten mass";
    EXPECT_LT(std::stod(rows[i][5]), 100) << "molten mass";
    EXPECT_GT(std::stod(rows[i][6]), 0) << "wall time";
    // what melted and what left as solid add up to the melting rate (the case's summary.json)
    EXPECT_NEAR(std::stod(rows[i][7]) + std::stod(rows[i][8]), std::stod(rows[i][3]), 1e-5 * std::stod(rows[i][3]));
  }
  EXPECT_GT(std::stod(rows[2][3]), 1.2 * std::stod(rows[1][3])) << "hotter gas melts faster";
  // The case folder holds the scene it ran: runnable by hand, the varied value applied.
  const auto scene = nlohmann::json::parse(slurp(f.out / rows[1][0] / "scene.json"));
  EXPECT_EQ(scene["physics"]["heat"]["convection"]["fluid_temperature"], "200 degC");
  EXPECT_TRUE(fs::exists(f.out / "plots/rate_vs_fluid_temperature.png"));
  EXPECT_TRUE(fs::exists(f.out / "study.resolved.json"));

  const fs::path kept = f.out / rows[1][0] / "summary.json";
  const auto kept_time = fs::last_write_time(kept);
  const std::string kept_text = slurp(kept);
  fs::remove_all(f.out / rows[2][0]);
  const auto second = run(cmd);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find(rows[1][0] + ": skipped"), std::string::npos) << second.output;
  EXPECT_EQ(second.output.find(rows[1][0] + ": started"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find(rows[2][0] + ": started"), std::string::npos) << second.output;
  EXPECT_EQ(fs::last_write_time(kept), kept_time);
  EXPECT_EQ(slurp(kept), kept_text);
  EXPECT_TRUE(fs::exists(f.out / rows[2][0] / "summary.json"));
  const auto again = csv(f.out / "results.csv");
  EXPECT_EQ(again[1], rows[1]) << "the skipped case's row, wall time included, comes from its summary";
  EXPECT_EQ(without_wall_time(again), without_wall_time(rows)) << "the rerun case gives the same numbers";

  // A crashed run leaves its folder without summary.json: it reruns, the finished one is skipped.
  fs::remove(f.out / rows[1][0] / "summary.json");
  const auto third = run(cmd + " --no-plots");
  ASSERT_EQ(third.exit_code, 0) << third.output;
  EXPECT_NE(third.output.find(rows[1][0] + ": started"), std::string::npos) << third.output;
  EXPECT_NE(third.output.find(rows[2][0] + ": skipped"), std::string::npos) << third.output;
}

TEST(StudyCommand, OnsetOfMeltingFromTheSummaryWhenItHasOne) {
  const StudyFiles f("onset", kStudy);
  const std::string cmd = "study " + f.study.string() + " --out " + f.out.string() + " --jobs 2 --threads 1 --no-plots";
  ASSERT_EQ(run(cmd).exit_code, 0);
  // melting_onset_s: a number is copied, null or absent gives an empty cell.
  for (const auto& [name, onset] : {std::pair{"fluid_temperature-200degC", nlohmann::json(0.125)},
                                    std::pair{"fluid_temperature-250degC", nlohmann::json()}}) {
    const fs::path file = f.out / name / "summary.json";
    auto summary = nlohmann::json::parse(slurp(file));
    summary["melting_onset_s"] = onset;
    std::ofstream(file) << summary.dump(2);
  }
  ASSERT_EQ(run(cmd).exit_code, 0);
  const auto rows = csv(f.out / "results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][4], "0.125");
  EXPECT_EQ(rows[2][4], "");
}

TEST(StudyCommand, ShippedStudiesExpandAndValidate) {
  for (const auto& [file, cases] : {std::pair{"grooves-speed.json", 12}, std::pair{"shells.json", 5},
                                    std::pair{"speed.json", 3}, std::pair{"convergence.json", 4}}) {
    const auto r = run("study " + meltsim::test::source(std::string("examples/studies/") + file) +
                       " --out /tmp/meltsim_study_shipped --list");
    EXPECT_EQ(r.exit_code, 0) << file << "\n" << r.output;
    EXPECT_EQ(r.lines(), 1 + cases) << file << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists("/tmp/meltsim_study_shipped"));
}

TEST(StudyCommand, AFailedCaseIsReportedAndTheRestRuns) {
  // A time step far beyond the stability limit (forced) blows up: that case fails, the other runs.
  const StudyFiles f("failed", R"({"scene": "scene.json", "set": {"numerics.force_dt": true, "numerics.settle_time": 0},
    "zip": {"numerics.dt": ["auto", "3e-4 s"]}})");
  const auto r = run("study " + f.study.string() + " --out " + f.out.string() + " --jobs 2 --threads 1 --no-plots");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const auto rows = csv(f.out / "results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][0], "dt-auto");
  EXPECT_EQ(rows[1][2], "ok");
  EXPECT_EQ(rows[2][0], "dt-3e-4s");
  EXPECT_EQ(rows[2][2], "failed");
  EXPECT_NE(r.output.find("dt-3e-4s: failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 ok, 1 not ok"), std::string::npos) << r.output;
  // Failed is finished: the next run skips it, unless asked to rerun it.
  const auto again = run("study " + f.study.string() + " --out " + f.out.string() + " --no-plots");
  EXPECT_NE(again.output.find("dt-3e-4s: skipped"), std::string::npos) << again.output;
  const auto rerun = run("study " + f.study.string() + " --out " + f.out.string() + " --no-plots --rerun-failed");
  EXPECT_NE(rerun.output.find("dt-3e-4s: started"), std::string::npos) << rerun.output;
  EXPECT_NE(rerun.output.find("dt-auto: skipped"), std::string::npos) << rerun.output;
}

TEST(StudyCommand, ACaseThatEndsWithoutSummaryIsCrashedAndRerunsNextTime) {
  // A time step above the stability limit passes the study's checks (a scene check) but stops the
  // run before it writes anything (exit 2): that case crashed, the other runs.
  const StudyFiles f("crashed", R"({"scene": "scene.json", "zip": {"numerics.dt": ["auto", "1e-3 s"]}})");
  const std::string cmd = "study " + f.study.string() + " --out " + f.out.string() + " --jobs 2 --threads 1 --no-plots";
  const auto r = run(cmd);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("dt-1e-3s: crashed: ended without summary.json (exit code 2): error: numerics.dt"),
            std::string::npos)
      << r.output;
  const auto rows = csv(f.out / "results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], "ok");
  EXPECT_EQ(rows[2][2], "crashed");
  EXPECT_EQ(rows[2][3], "");
  const auto again = run(cmd);
  EXPECT_NE(again.output.find("dt-auto: skipped"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("dt-1e-3s: started"), std::string::npos) << again.output;
}

TEST(StudyCommand, MpiFarmGivesTheSameResultsAsTheLocalRun) {
  if (std::string(MELTSIM_MPIRUN).empty()) GTEST_SKIP() << "mpirun was not found at configure time (install openmpi-bin)";
  const StudyFiles f("mpi", kStudy);
  const fs::path local = f.dir / "local", farm = f.dir / "farm";
  const auto a = run("study " + f.study.string() + " --out " + local.string() + " --jobs 2 --threads 1 --no-plots");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto r = meltsim::test::run_command(std::string(MELTSIM_MPIRUN) + " --oversubscribe --allow-run-as-root -n 2 " +
                                            MELTSIM_BINARY + " study " + f.study.string() + " --out " + farm.string() +
                                            " --threads 1 --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(rank 1)"), std::string::npos) << "rank 1 ran a case:\n" << r.output;
  EXPECT_NE(r.output.find("2 cases, 2 ok"), std::string::npos) << r.output;
  EXPECT_EQ(without_wall_time(csv(farm / "results.csv")), without_wall_time(csv(local / "results.csv")));
}

TEST(StudyCommand, SlurmArrayTasksRunOneCaseEachThenTheStudyCollects) {
  const StudyFiles f("slurm", kStudy);
  const std::string study = "study " + f.study.string() + " --out " + f.out.string();
  const auto e = run(study + " --export slurm --sbatch=--time=00:10:00");
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const std::string script = slurp(f.out / "study.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=0-1\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --time=00:10:00\n"), std::string::npos) << script;
  EXPECT_NE(script.find("--case \"$SLURM_ARRAY_TASK_ID\""), std::string::npos) << script;
  EXPECT_FALSE(fs::exists(f.out / "results.csv"));
  // What array task 1 runs.
  const auto task = run(study + " --case 1 --threads 1");
  ASSERT_EQ(task.exit_code, 0) << task.output;
  EXPECT_TRUE(fs::exists(f.out / "fluid_temperature-250degC/summary.json"));
  EXPECT_FALSE(fs::exists(f.out / "fluid_temperature-200degC"));
  EXPECT_FALSE(fs::exists(f.out / "results.csv")) << "array tasks leave results.csv to the collecting run";
  // While the array runs: what is finished so far, running nothing.
  const auto partial = run(study + " --collect --no-plots");
  EXPECT_EQ(partial.exit_code, 1) << partial.output;
  EXPECT_FALSE(fs::exists(f.out / "fluid_temperature-200degC"));
  const auto rows = csv(f.out / "results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], "missing");
  EXPECT_EQ(rows[2][2], "ok");
  // A new export only holds what is left.
  ASSERT_EQ(run(study + " --export slurm").exit_code, 0);
  EXPECT_NE(slurp(f.out / "study.sbatch").find("#SBATCH --array=0\n"), std::string::npos);
  const auto collect = run(study + " --threads 1 --no-plots");
  ASSERT_EQ(collect.exit_code, 0) << collect.output;
  EXPECT_NE(collect.output.find("fluid_temperature-250degC: skipped"), std::string::npos) << collect.output;
  const auto all = csv(f.out / "results.csv");
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[1][2], "ok");
  EXPECT_EQ(all[2], rows[2]);
  EXPECT_EQ(run(study + " --case 2").exit_code, 2);
}

TEST(StudyCommand, AStoppedStudyStopsItsCases) {
  // Cases of 300 s process time in gas below the melting point (minutes each: granules that all
  // melt would end a case within a second or two, racing the signal); SIGTERM once both run.
  const StudyFiles f("stop", R"({"scene": "scene.json",
    "set": {"numerics.end_time": "300 s", "physics.heat.convection.fluid_temperature": "100 degC"},
    "grid": {"physics.melting.shells": [2, 3]}})");
  // sh stop.sh MELTSIM STUDY OUT: prints "study <exit status>" and "state <pid> <state letter>" per case.
  const auto script = meltsim::test::write_file(f.dir.filename().string(), "stop.sh", R"sh(
"$1" study "$2" --out "$3" --jobs 2 --threads 1 --no-plots > /dev/null 2>&1 &
pid=$!
for i in $(seq 100); do [ -f "$3/shells-2/log.txt" ] && [ -f "$3/shells-3/log.txt" ] && break; sleep 0.1; done
sleep 0.2
cases=$(pgrep -P $pid)
kill -TERM $pid
wait $pid
echo "study $?"
sleep 0.5
# Killed cases may linger as zombies (their parent is gone); running ones are R or S.
for c in $cases; do echo "state $c $(sed -n 's/^State:[[:space:]]*\(.\).*/\1/p' /proc/$c/status 2>/dev/null)"; done
)sh");
  const auto r = meltsim::test::run_command("sh " + script.string() + " " + MELTSIM_BINARY + " " + f.study.string() + " " +
                                            f.out.string());
  EXPECT_NE(r.output.find("study 143"), std::string::npos) << "ended by SIGTERM:\n" << r.output;
  std::istringstream lines(r.output);
  int cases = 0;
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("state ", 0) == 0) {
      ++cases;
      const char state = line.back();
      EXPECT_TRUE(state == 'Z' || state == ' ') << "a case still runs: " << line;
    }
  EXPECT_EQ(cases, 2) << r.output;
  // A case stopped by the signal either wrote nothing yet or says it was interrupted.
  for (const char* name : {"shells-2", "shells-3"}) {
    const auto summary = f.out / name / "summary.json";
    if (fs::exists(summary))
      EXPECT_EQ(nlohmann::json::parse(slurp(summary)).value("status", ""), "interrupted") << name;
  }
}

TEST(StudyCommand, ListPrintsTheCasesAndRunsNothing) {
  const StudyFiles f("list", R"({"scene": "scene.json", "labels": {"physics.melting.shells": "n"},
    "grid": {"physics.melting.shells": [1, 3], "physics.heat.convection.fluid_temperature": ["200 degC", "250 degC"]}})");
  const auto r = run("study " + f.study.string() + " --out " + f.out.string() + " --list");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.lines(), 5) << r.output;
  // The first grid key varies slowest.
  const auto a = r.output.find("n-1_fluid_temperature-200degC"), b = r.output.find("n-1_fluid_temperature-250degC"),
             c = r.output.find("n-3_fluid_temperature-200degC");
  ASSERT_NE(c, std::string::npos) << r.output;
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  EXPECT_FALSE(fs::exists(f.out));
}

TEST(StudyCommand, ReportOfAStudyFolder) {
  const StudyFiles f("report", kStudy);
  ASSERT_EQ(run("study " + f.study.string() + " --out " + f.out.string() + " --jobs 2 --threads 1 --no-plots").exit_code, 0);
  const auto r = run("report " + f.out.string() + " --out " + (f.dir / "report").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string html = slurp(f.dir / "report/report.html"), md = slurp(f.dir / "report/report.md");
  EXPECT_NE(html.find("<td>fluid_temperature-250degC</td>"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_NE(md.find("| fluid_temperature-200degC | 200 degC | ok |"), std::string::npos) << md;
  EXPECT_NE(md.find("](images/rate_vs_fluid_temperature.png)"), std::string::npos) << md;
  EXPECT_TRUE(fs::exists(f.dir / "report/images/rate_vs_fluid_temperature.png"));
}

TEST(StudyCommand, UnknownKey) {
  expect_bad_study("bad_key", R"({"scene": "scene.json", "grid": {"physics.melting.shelz": [2, 3]}})",
                   "physics.melting.shelz");
}

TEST(StudyCommand, EmptyParameterList) {
  expect_bad_study("bad_empty", R"({"scene": "scene.json", "grid": {"physics.melting.shells": []}})",
                   "physics.melting.shells");
}

TEST(StudyCommand, ZipListsOfUnequalLength) {
  expect_bad_study("bad_zip", R"({"scene": "scene.json",
    "zip": {"physics.melting.shells": [2, 3], "numerics.end_time": ["0.1 s"]}})", "numerics.end_time");
}

TEST(StudyCommand, BaseSceneThatFailsValidation) {
  std::string scene = kScene;
  scene.replace(scene.find("\"count\": 30"), 11, "\"count\": -3");
  expect_bad_study("bad_scene", R"({"scene": "scene.json", "grid": {"physics.melting.shells": [2, 3]}})",
                   "particles.fill.count", scene);
}

TEST(StudyCommand, BadValueOfAVariedKey) {
  expect_bad_study("bad_value", R"({"scene": "scene.json", "grid": {"physics.heat.convection.fluid_temperature": ["200 degC", "3 rpm"]}})",
                   "physics.heat.convection.fluid_temperature");
}
