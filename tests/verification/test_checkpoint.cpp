// Checkpoints and resume (issue 9): a run killed with SIGKILL, or stopped with SIGTERM, and then
// resumed with `meltsim run --resume` ends in the same state as the run left alone, bit for bit
// on the same thread count: the same timeseries.csv, the same summary.json (but for wall time
// and memory), the same last snapshot in run.h5 as doubles. Also: the last two checkpoints are
// kept, a spoilt newest checkpoint falls back to the one before, a study killed mid-case resumes
// the case, a full disk stops a run cleanly and it resumes, and bad resumes exit 2.
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

using meltsim::test::run;
using meltsim::test::slurp;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// 300 granules just below the melting temperature on a 200 degC floor (no convection to cool them),
// stirred by a paddle at 60 rpm
// (a moving mesh part), with the static fluid on and melting granules removed (r_min 0.9): every
// kind of state a checkpoint must carry. Deterministic thread balance, so 2 threads repeat.
std::string paddle_scene(const fs::path& dir) {
  fs::create_directories(dir);
  std::ofstream(dir / "floor.stl") << meltsim::test::box_stl(-0.04, -0.04, -0.005, 0.04, 0.04, 0);
  std::ofstream(dir / "paddle.stl") << meltsim::test::box_stl(-0.012, -0.002, 0.002, 0.012, 0.002, 0.008);
  std::ofstream(dir / "scene.json") << R"({
    "geometry": {"kind": "stl", "parts": [
        {"file": "floor.stl", "temperature": "200 degC"},
        {"file": "paddle.stl", "temperature": "150 degC", "motion": {"rotate": {"axis": [0, 0, 1], "origin": [0, 0, 0], "rpm": 60}}}],
      "domain": {"box": [[-0.045, -0.045, -0.01], [0.045, 0.045, 0.04]]}},
    "particles": {"fill": {"count": 300, "region": [[-0.014, -0.014, 0.01], [0.014, 0.014, 0.038]]}, "diameter": "3.5 mm",
                  "temperature": "144.9 degC"},
    "material": {"base": "pp-moplen-rp210g", "latent_heat": "500 J/kg"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "melting": {"r_min": 0.9}, "heat": {"convection": {"model": "none"}},
                "fluid": {"enabled": true, "mode": "static", "cell_size": "4 mm"}},
    "numerics": {"settle_time": "0.05 s", "end_time": "0.3 s", "checkpoint_interval": "0.04 s", "deterministic": true},
    "output": {"interval": "0.01 s"}
  })";
  return (dir / "scene.json").string();
}

// Starts `meltsim ARGS` in the background (output to `log`); returns its pid.
pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{MELTSIM_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);  // its own group: a study's children are killed with it
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = -1;
  const int err = posix_spawn(&pid, all[0].c_str(), &files, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  posix_spawnattr_destroy(&attr);
  return err == 0 ? pid : -1;
}

std::size_t count_checkpoints(const fs::path& run) {
  std::size_t n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(run / "checkpoints", ec), end; !ec && it != end; it.increment(ec))
    n += it->path().extension() == ".h5";
  return n;
}

// Waits until `ready()` (polling), then sends `sig` to the process group; returns the wait status.
template <class Ready>
int interrupt_when(pid_t pid, Ready ready, int sig) {
  int status = 0;
  for (int k = 0; k < 3000; ++k) {  // at most 5 min
    if (waitpid(pid, &status, WNOHANG) == pid) return status;  // ended by itself: the caller's check fails
    if (ready()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ::kill(-pid, sig);
  waitpid(pid, &status, 0);
  return status;
}

json summary_without_timing(const fs::path& run) {
  json j = json::parse(slurp(run / "summary.json"));
  for (const char* k : {"wall_time_s", "particle_steps_per_s", "peak_memory_mb", "wall_time_breakdown"}) j.erase(k);
  if (j.contains("fluid")) j["fluid"].erase("wall_time_s"), j["fluid"].erase("wall_time_share");
  return j;
}

// The last snapshot's particle arrays in run.h5, as doubles.
std::vector<double> last_snapshot(const fs::path& run, const char* what) {
  std::vector<double> v;
  const hid_t f = H5Fopen((run / "run.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return v;
  hsize_t count = 0;
  const hid_t g = H5Gopen2(f, "/particles", H5P_DEFAULT);
  H5Gget_num_objs(g, &count);
  H5Gclose(g);
  char name[64];
  std::snprintf(name, sizeof name, "/particles/%05d/%s", int(count) - 1, what);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  if (d >= 0) {
    const hid_t s = H5Dget_space(d);
    v.resize(std::size_t(H5Sget_simple_extent_npoints(s)));
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(s), H5Dclose(d);
  }
  H5Fclose(f);
  return v;
}

void expect_same_run(const fs::path& a, const fs::path& b) {
  EXPECT_EQ(slurp(a / "timeseries.csv"), slurp(b / "timeseries.csv"));
  EXPECT_EQ(summary_without_timing(a).dump(1), summary_without_timing(b).dump(1));
  EXPECT_EQ(slurp(a / "particles_final.csv"), slurp(b / "particles_final.csv"));
  for (const char* what : {"position", "velocity", "temperature", "diameter"}) {
    const auto x = last_snapshot(a, what), y = last_snapshot(b, what);
    ASSERT_FALSE(x.empty()) << what;
    EXPECT_TRUE(x == y) << what << ": the last snapshot differs";  // bit for bit
  }
  EXPECT_EQ(slurp(a / "vtk" / "particles.pvd"), slurp(b / "vtk" / "particles.pvd"));
}

struct Runs {
  fs::path dir, scene, full;
  explicit Runs(const std::string& name) {
    dir = fs::temp_directory_path() / ("meltsim_checkpoint_" + name);
    fs::remove_all(dir);
    scene = paddle_scene(dir);
    full = dir / "full";
  }
};

}  // namespace

TEST(Checkpoint, KilledRunResumedEqualsTheRunLeftAloneBitForBit) {
  Runs r("kill");
  const auto full = run("run " + r.scene.string() + " --out " + r.full.string() + " --threads 2 --quiet");
  ASSERT_EQ(full.exit_code, 0) << full.output;
  const json s = json::parse(slurp(r.full / "summary.json"));
  ASSERT_GT(s["molten_mass_percent"].get<double>(), 0.0) << "the scene must melt for the test to mean something";
  ASSERT_LT(s["particles_final"].get<int>(), 300);  // granules melted away or left: removals happened
  EXPECT_EQ(count_checkpoints(r.full), 2u) << "the last two checkpoints are kept";

  // Killed once the third checkpoint (t = 0.07 s of 0.3 s) is written: at most one interval lost.
  const fs::path part = r.dir / "part";
  const pid_t pid = start({"run", r.scene.string(), "--out", part.string(), "--threads", "2", "--quiet"}, r.dir / "part.log");
  ASSERT_GT(pid, 0);
  const int status = interrupt_when(pid, [&] { return fs::exists(part / "checkpoints" / "checkpoint_0000004860.h5") ||
                                                      count_checkpoints(part) >= 2 && fs::exists(part / "vtk" / "particles_00005.vtp"); },
                                    SIGKILL);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed: " << slurp(r.dir / "part.log");
  ASSERT_FALSE(fs::exists(part / "summary.json"));
  // The same checkpoint resumed on one thread: the same physics, other round-off, which the
  // stirred bed amplifies (chaos): the molten mass came out 9.10 % against 8.49 % when this test
  // was written (a resume near the end agreed to 6e-10). Books balanced, molten mass alike.
  const fs::path other = r.dir / "other";
  fs::copy(part, other, fs::copy_options::recursive);
  const auto one = run("run --resume " + other.string() + " --threads 1 --quiet");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const json s1 = json::parse(slurp(other / "summary.json"));
  EXPECT_NEAR(s1["molten_mass_percent"].get<double>(), s["molten_mass_percent"].get<double>(),
              0.15 * s["molten_mass_percent"].get<double>());
  EXPECT_LT(std::abs(s1["energy_balance_relative_error"].get<double>()), 1e-9);
  EXPECT_LT(std::abs(s1["fluid"]["melt_balance_relative_error"].get<double>()), 1e-9);
  const auto resumed = run("run --resume " + part.string() + " --threads 2");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming"), std::string::npos) << resumed.output;
  expect_same_run(r.full, part);

  // A finished run has nothing to resume.
  const auto again = run("run --resume " + part.string());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_EQ(again.lines(), 1) << again.output;
  EXPECT_NE(again.output.find("nothing to resume"), std::string::npos) << again.output;
}

TEST(Checkpoint, SigtermWritesACheckpointAndResumesEvenFromASpoiltOne) {
  Runs r("term");
  ASSERT_EQ(run("run " + r.scene.string() + " --out " + r.full.string() + " --threads 1 --quiet").exit_code, 0);
  const fs::path part = r.dir / "part";
  const pid_t pid = start({"run", r.scene.string(), "--out", part.string(), "--threads", "1", "--quiet"}, r.dir / "part.log");
  ASSERT_GT(pid, 0);
  const int status = interrupt_when(pid, [&] { return fs::exists(part / "vtk" / "particles_00012.vtp"); }, SIGTERM);
  ASSERT_TRUE(WIFEXITED(status)) << slurp(r.dir / "part.log");
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << slurp(r.dir / "part.log");
  const json s = json::parse(slurp(part / "summary.json"));
  EXPECT_EQ(s["status"], "interrupted");
  EXPECT_NE(s["reason"].get<std::string>().find("--resume"), std::string::npos);
  EXPECT_TRUE(fs::exists(part / "run.h5")) << "an interrupted run's run.h5 is readable";
  ASSERT_EQ(count_checkpoints(part), 2u);

  // Resumed on more threads than it was saved with: the threads that join have buffers too (this
  // crashed until session 17). Other round-off, so the molten mass alike and the books balanced.
  const fs::path grown = r.dir / "grown";
  fs::copy(part, grown, fs::copy_options::recursive);
  const auto two = run("run --resume " + grown.string() + " --threads 2 --quiet");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  const json s2 = json::parse(slurp(grown / "summary.json"));
  const json s_full = json::parse(slurp(r.full / "summary.json"));
  EXPECT_EQ(s2["threads"], 2);
  EXPECT_NEAR(s2["molten_mass_percent"].get<double>(), s_full["molten_mass_percent"].get<double>(),
              0.15 * s_full["molten_mass_percent"].get<double>());
  EXPECT_LT(std::abs(s2["energy_balance_relative_error"].get<double>()), 1e-9);

  // The newest checkpoint spoilt (a disk error): the resume takes the one before, says so, and
  // still ends where the run left alone does (both lie on its path).
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(part / "checkpoints")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  fs::resize_file(files.back(), fs::file_size(files.back()) / 3);
  const auto resumed = run("run --resume " + part.string() + " --threads 1 --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("skipped a checkpoint"), std::string::npos) << resumed.output;
  expect_same_run(r.full, part);
}

// A full disk, made with a file size limit (ulimit -f; SIGXFSZ ignored, so a write past the limit
// fails with EFBIG as it would with ENOSPC on a full disk). The limit is raised step by step from
// 0.2 MB until a run has written a checkpoint before a file outgrew the limit. Every stopped run:
// exit code 1 (not a crash), one line naming the file and the reason, no half-written files, and
// summary.json with status failed. Then, with room again, the resume ends where the run left
// alone does.
TEST(Checkpoint, AFullDiskStopsTheRunCleanlyAndItResumesOnceThereIsRoom) {
  Runs r("full_disk");
  ASSERT_EQ(run("run " + r.scene.string() + " --out " + r.full.string() + " --threads 1 --quiet").exit_code, 0);
  const std::uintmax_t largest = fs::file_size(r.full / "run.h5");
  fs::path stopped;
  int tries = 0;
  for (std::uintmax_t kb = 200; kb * 1024 < largest && stopped.empty(); kb = kb * 5 / 4, ++tries) {
    const fs::path out = r.dir / ("limit_" + std::to_string(kb));
    const auto res = meltsim::test::run_command("sh -c \"trap '' XFSZ; ulimit -f " + std::to_string(kb) + "; exec " +
                                                MELTSIM_BINARY + " run " + r.scene.string() + " --out " + out.string() +
                                                " --threads 1 --quiet\"");
    ASSERT_EQ(res.exit_code, 1) << "limit " << kb << " KB: " << res.output;
    EXPECT_EQ(res.lines(), 1) << res.output;
    EXPECT_EQ(res.output.rfind("error: cannot write " + out.string(), 0), 0u) << res.output;
    EXPECT_NE(res.output.find("File too large"), std::string::npos) << res.output;
    for (const auto& e : fs::recursive_directory_iterator(out))
      EXPECT_NE(e.path().extension(), ".tmp") << "a half-written file is left: " << e.path();
    const json s = json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(s["status"], "failed");
    EXPECT_EQ(s["reason"].get<std::string>() + "\n", res.output.substr(7));
    if (count_checkpoints(out) > 0) {
      EXPECT_NE(res.output.find("meltsim run --resume " + out.string()), std::string::npos) << res.output;
      stopped = out;
    }
  }
  ASSERT_FALSE(stopped.empty()) << "no limit below run.h5's size (" << largest << " B) stopped the run after a checkpoint";
  EXPECT_GE(tries, 2) << "the first limit already let a checkpoint through: the test saw no early stop";
  const auto resumed = run("run --resume " + stopped.string() + " --threads 1 --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(json::parse(slurp(stopped / "summary.json"))["status"], "ok");
  EXPECT_EQ(slurp(r.full / "timeseries.csv"), slurp(stopped / "timeseries.csv"));
  EXPECT_EQ(slurp(r.full / "particles_final.csv"), slurp(stopped / "particles_final.csv"));
  EXPECT_EQ(summary_without_timing(r.full).dump(1), summary_without_timing(stopped).dump(1));
  EXPECT_TRUE(fs::exists(stopped / "run.h5"));
}

TEST(Checkpoint, BadResumesExitWithCodeTwoAndOneLine) {
  Runs r("bad");
  const fs::path empty = r.dir / "empty";
  fs::create_directories(empty);
  auto res = run("run --resume " + empty.string());
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_EQ(res.lines(), 1) << res.output;
  EXPECT_NE(res.output.find("scene.resolved.json"), std::string::npos) << res.output;

  res = run("run " + r.scene.string() + " --resume " + empty.string());
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_EQ(res.lines(), 1) << res.output;

  // A run folder without checkpoints (checkpoint_interval 0, never interrupted).
  const fs::path plain = r.dir / "plain";
  ASSERT_EQ(run("run " + r.scene.string() + " --out " + plain.string() +
                " --set numerics.checkpoint_interval=0 --set numerics.end_time=0.01 --quiet").exit_code, 0);
  fs::remove(plain / "summary.json");
  res = run("run --resume " + plain.string());
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_EQ(res.lines(), 1) << res.output;
  EXPECT_NE(res.output.find("no readable checkpoint"), std::string::npos) << res.output;

  // A checkpoint of another scene (scene.resolved.json edited since) is refused, naming --resume.
  const fs::path edited = r.dir / "edited";
  ASSERT_EQ(run("run " + r.scene.string() + " --out " + edited.string() + " --set numerics.end_time=0.05 --quiet").exit_code, 0);
  fs::remove(edited / "summary.json");
  json scene = json::parse(slurp(edited / "scene.resolved.json"));
  scene["particles"]["temperature"] = 400.0;
  std::ofstream(edited / "scene.resolved.json") << scene.dump(2);
  res = run("run --resume " + edited.string());
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_EQ(res.lines(), 1) << res.output;
  EXPECT_NE(res.output.find("--resume"), std::string::npos) << res.output;
}

TEST(Checkpoint, KilledStudyResumesItsCasesAndGivesTheSameResults) {
  Runs r("study");
  std::ofstream(r.dir / "study.json") << R"({"name": "seeds", "scene": "scene.json",
    "grid": {"particles.seed": [1, 2]}})";
  const fs::path alone = r.dir / "alone", killed = r.dir / "killed";
  const auto ref = run("study " + (r.dir / "study.json").string() + " --out " + alone.string() + " --jobs 1 --threads 2 --no-plots");
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  // Killed (the study and its case) while the second case runs, past its first checkpoints.
  const pid_t pid = start({"study", (r.dir / "study.json").string(), "--out", killed.string(), "--jobs", "1", "--threads",
                           "2", "--no-plots"},
                          r.dir / "killed.log");
  ASSERT_GT(pid, 0);
  const auto second = [&]() -> fs::path {
    for (const auto& e : fs::directory_iterator(killed))
      if (e.is_directory() && !fs::exists(e.path() / "summary.json") && count_checkpoints(e.path()) >= 2) return e.path();
    return {};
  };
  const int status = interrupt_when(pid, [&] {
    std::error_code ec;
    return fs::exists(killed, ec) && !second().empty();
  }, SIGKILL);
  ASSERT_TRUE(WIFSIGNALED(status)) << slurp(r.dir / "killed.log");
  const auto again = run("study " + (r.dir / "study.json").string() + " --out " + killed.string() + " --jobs 1 --threads 2 --no-plots");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  // The same results but for the wall time column.
  auto strip = [](const fs::path& csv) {  // results.csv without its wall_time_s column
    std::istringstream in(slurp(csv));
    std::string out;
    long skip = -1;
    for (std::string line; std::getline(in, line);) {
      std::istringstream cells(line);
      long k = 0;
      for (std::string c; std::getline(cells, c, ','); ++k) {
        if (skip < 0 && c == "wall_time_s") skip = k;
        if (k != skip) out += c + ",";
      }
      out += "\n";
    }
    return out;
  };
  EXPECT_EQ(strip(alone / "results.csv"), strip(killed / "results.csv"));
  for (const char* c : {"seed-1", "seed-2"}) {
    SCOPED_TRACE(c);
    expect_same_run(alone / c, killed / c);
  }
}
