#include <meltsim/postprocess/display.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

extern char** environ;

namespace meltsim::postprocess {

namespace {
std::string find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const auto candidate = std::filesystem::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return {};
}
}  // namespace

VirtualDisplay::VirtualDisplay() {
  if (const char* d = std::getenv("DISPLAY"); d && *d) {
    name_ = d;
    return;
  }
  const std::string xvfb = find_on_path("Xvfb");
  if (xvfb.empty())
    throw std::runtime_error(
        "rendering needs an X server: DISPLAY is not set and Xvfb is not on PATH (apt-get install xvfb, or "
        "scripts/setup)");
  // A display number no other server holds (its lock file); Xvfb exits at once if it is taken anyway.
  for (int n = 90; n < 190; ++n) {
    if (std::filesystem::exists("/tmp/.X" + std::to_string(n) + "-lock")) continue;
    const std::string display = ":" + std::to_string(n);
    std::vector<std::string> args{xvfb, display, "-screen", "0", "1920x1080x24", "-nolisten", "tcp", "-noreset"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t io;
    posix_spawn_file_actions_init(&io);
    posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&io, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, xvfb.c_str(), &io, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&io);
    if (rc != 0) throw std::runtime_error("cannot start " + xvfb + " (error " + std::to_string(rc) + ")");
    const auto socket = "/tmp/.X11-unix/X" + std::to_string(n);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    bool alive = true, ready = false;
    while (std::chrono::steady_clock::now() < until) {
      int status = 0;
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        alive = false;
        break;
      }
      if (std::filesystem::exists(socket)) {
        ready = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (ready) {
      pid_ = pid, name_ = display;
      ::setenv("DISPLAY", display.c_str(), 1);
      return;
    }
    if (alive) ::kill(pid, SIGKILL), ::waitpid(pid, nullptr, 0);
  }
  throw std::runtime_error("rendering needs an X server: DISPLAY is not set and Xvfb (" + xvfb +
                           ") did not start on any display :90-:189");
}

VirtualDisplay::~VirtualDisplay() {
  if (pid_ <= 0) return;
  ::unsetenv("DISPLAY");
  ::kill(pid_, SIGTERM);
  ::waitpid(pid_, nullptr, 0);
}

}  // namespace meltsim::postprocess
