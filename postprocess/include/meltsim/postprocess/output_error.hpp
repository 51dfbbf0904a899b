#pragma once
// A result file could not be written (disk full, file too large, folder gone). The run stops with
// the file and the system's reason, removes what it had half written, and can be resumed from its
// last checkpoint once there is room.
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace meltsim::postprocess {

struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "cannot write FILE: No space left on device" (errno `err`; no reason when it is 0).
inline OutputError cannot_write(const std::filesystem::path& file, int err) {
  return OutputError("cannot write " + file.string() + (err ? std::string(": ") + std::strerror(err) : std::string()));
}

}  // namespace meltsim::postprocess
