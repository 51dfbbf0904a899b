#pragma once
// Small file helpers the tests share: read a whole file, write a scene into a test's temp folder.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace meltsim::test {

inline std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes `text` to <temp>/<folder>/<name> and returns the path.
inline std::filesystem::path write_file(const std::string& folder, const std::string& name, const std::string& text) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / folder;
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

}  // namespace meltsim::test
