#pragma once
// Helpers for the benchmarks: driving a reference code through its command line, medians.
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

namespace meltsim::bench {

// Shortest text that reads back as the same double.
std::string num(double v);

// The first of `names` that is an executable file in a directory of PATH.
std::optional<std::filesystem::path> find_on_path(std::initializer_list<const char*> names);

// Runs argv in dir with stdin from /dev/null and stdout + stderr into `out`; returns the exit code
// (-1 when killed by a signal or the program could not be started). env: the environment
// ("NAME=value" entries) instead of this process's.
int run_process(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                const std::filesystem::path& out, const std::vector<std::string>* env = nullptr);

// The median of the values (of an even count, the mean of the middle two; 0 for none).
double median(std::vector<double> values);

// The whole file (empty when it cannot be read).
std::string read_text(const std::filesystem::path& p);

}  // namespace meltsim::bench
