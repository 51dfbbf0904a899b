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

// Every writer writes `file` under a temporary name `tmp` first. A failed write: the temporary is
// removed and cannot_write(file, err) thrown.
[[noreturn]] inline void discard_temporary(const std::filesystem::path& tmp, const std::filesystem::path& file, int err) {
  std::error_code ignored;
  std::filesystem::remove(tmp, ignored);
  throw cannot_write(file, err);
}

// The finished temporary renamed onto `file` (or discarded, with the rename's reason).
inline void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& file) {
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) discard_temporary(tmp, file, ec.value());
}

}  // namespace meltsim::postprocess
