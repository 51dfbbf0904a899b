#include <meltsim/studies/case_folder.hpp>

#include <meltsim/postprocess/checkpoint_file.hpp>
#include <meltsim/postprocess/geometry_outputs.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <sstream>

extern char** environ;

namespace meltsim::studies {

using nlohmann::json;

namespace {
std::optional<double> number(const json& j, const char* key) {
  if (j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}

std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string scene_text(const Study& study, const Case& c) { return case_scene(study, c).dump(2) + "\n"; }

// The last non-empty line of the case's log: why a run ended without summary.json.
std::string last_log_line(const std::filesystem::path& dir) {
  std::ifstream in(dir / "log.txt");
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// The children running now, for stop_running_cases (a signal handler: no locks, no allocation).
std::array<std::atomic<pid_t>, 1024> running{};

void remember(pid_t pid) {
  for (auto& slot : running) {
    pid_t empty = 0;
    if (slot.compare_exchange_strong(empty, pid)) return;
  }
}

void forget(pid_t pid) {
  for (auto& slot : running) {
    pid_t mine = pid;
    if (slot.compare_exchange_strong(mine, 0)) return;
  }
}

void on_signal(int sig) {
  stop_running_cases();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
}  // namespace

void stop_running_cases() {
  for (auto& slot : running)
    if (const pid_t pid = slot.load(); pid > 0) ::kill(pid, SIGTERM);
}

void stop_cases_on_signals() {
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) std::signal(sig, on_signal);
}

std::optional<int> wait_case(pid_t pid, bool block) {
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, block ? 0 : WNOHANG);
    if (r == pid) break;
    if (r == 0) return std::nullopt;  // still running
    if (errno == EINTR) continue;
    throw std::runtime_error("waitpid " + std::to_string(pid) + ": " + std::strerror(errno));
  }
  forget(pid);
  return status;
}

std::filesystem::path case_dir(const std::filesystem::path& out, const Case& c) { return out / c.name; }

CaseResult read_result(const std::filesystem::path& dir) {
  CaseResult r;
  std::ifstream in(dir / "summary.json");
  if (!in) return r;
  json s;
  try {
    s = json::parse(in);
  } catch (const json::exception&) {
    return r;  // written atomically, so not a finished run's
  }
  if (!s.is_object() || !s.contains("status") || !s["status"].is_string()) return r;
  r.status = s["status"].get<std::string>();
  r.reason = s.value("reason", "");
  r.melting_rate_g_per_min = number(s, "melting_rate_g_per_min");
  r.melting_onset_s = number(s, "melting_onset_s");  // null or absent: melting did not start, or an older run
  r.molten_mass_percent = number(s, "molten_mass_percent");
  r.wall_time_s = number(s, "wall_time_s");
  r.melted_rate_g_per_min = number(s, "melted_rate_g_per_min");
  r.lost_rate_g_per_min = number(s, "lost_rate_g_per_min");
  return r;
}

std::optional<CaseResult> finished_result(const Study& study, const Case& c, const std::filesystem::path& out) {
  const auto dir = case_dir(out, c);
  CaseResult r = read_result(dir);
  if (r.status == "missing" || r.status == "interrupted") return std::nullopt;  // (re)started or resumed
  // A case folder of an earlier version of the study (another base scene or `set`) reruns.
  if (slurp(dir / "scene.json") != scene_text(study, c)) return std::nullopt;
  r.skipped = true;
  return r;
}

pid_t start_case(const Study& study, const Case& c, const std::filesystem::path& out, int threads,
                 const std::filesystem::path& executable) {
  const auto dir = case_dir(out, c);
  std::error_code ec;
  // A case killed or interrupted after a checkpoint of this very scene goes on from there;
  // otherwise a crashed run's partial outputs must not mix with the new ones.
  const bool resume = slurp(dir / "scene.json") == scene_text(study, c) &&
                      std::filesystem::exists(dir / "scene.resolved.json") && !postprocess::list_checkpoints(dir).empty();
  if (!resume) {
    std::filesystem::remove_all(dir, ec);
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error(dir.string() + ": cannot create the case folder (" + ec.message() + ")");
    postprocess::write_text_atomically(dir / "scene.json", scene_text(study, c));
  }

  const std::string exe = executable.string(), scene = (dir / "scene.json").string(), out_dir = dir.string(),
                    log = (dir / "log.txt").string(), n = std::to_string(threads);
  std::vector<std::string> args{exe, "run", scene, "--out", out_dir, "--threads", n, "--quiet"};
  if (resume) args = {exe, "run", "--resume", out_dir, "--threads", n, "--quiet"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | (resume ? O_APPEND : O_TRUNC),
                                   0644);
  posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&files, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  pid_t pid = -1;
  const int err = posix_spawn(&pid, exe.c_str(), &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  if (err != 0) throw std::runtime_error("cannot start " + exe + " for case " + c.name + ": " + std::strerror(err));
  remember(pid);
  return pid;
}

CaseResult finish_case(const std::filesystem::path& dir, int wait_status) {
  CaseResult r = read_result(dir);
  if (r.status != "missing") return r;
  r.status = "crashed";
  const std::string why = WIFSIGNALED(wait_status) ? "killed by signal " + std::to_string(WTERMSIG(wait_status))
                                                   : "exit code " + std::to_string(WEXITSTATUS(wait_status));
  const std::string last = last_log_line(dir);
  r.reason = "ended without summary.json (" + why + ")" + (last.empty() ? "" : ": " + last);
  return r;
}

}  // namespace meltsim::studies
