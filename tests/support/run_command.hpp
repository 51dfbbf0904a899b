#pragma once
// Runs the meltsim binary (or any command) and captures its exit code and output, for CLI tests.
#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace meltsim::test {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
  int lines() const {
    int n = 0;
    for (char c : output) n += c == '\n';
    return n;
  }
};

// Any shell command line.
inline CommandResult run_command(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  CommandResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The meltsim binary with these arguments.
inline CommandResult run(const std::string& args) { return run_command(std::string(MELTSIM_BINARY) + " " + args); }

inline std::string source(const std::string& relative) { return std::string(MELTSIM_SOURCE_DIR) + "/" + relative; }

}  // namespace meltsim::test
