// A resumed run whose checkpoint an older version wrote: its timeseries rows are carried over
// under this version's header, by column name.
#include <meltsim/postprocess/run_writer.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

using meltsim::postprocess::timeseries_under_current_columns;

namespace {
std::string header(const std::vector<std::string>& cols) {
  std::string h;
  for (std::size_t c = 0; c < cols.size(); ++c) h += (c ? "," : "") + cols[c];
  return h;
}
}  // namespace

TEST(RunWriter, ACheckpointsTimeseriesWithTheCurrentColumnsIsKeptAsItIs) {
  const auto cols = meltsim::solver::TimeseriesRow::columns();
  std::string row;
  for (std::size_t c = 0; c < cols.size(); ++c) row += (c ? "," : "") + std::to_string(c);
  const std::string csv = header(cols) + "\n" + row + "\n";
  EXPECT_EQ(timeseries_under_current_columns(csv), csv);
}

TEST(RunWriter, AnOlderTimeseriesGetsEachValueUnderItsNameAndZeroInColumnsItLacked) {
  // The old version: the columns in another order, one of today's missing, one no longer written.
  const auto cols = meltsim::solver::TimeseriesRow::columns();
  ASSERT_GE(cols.size(), 3u);
  std::vector<std::string> old(cols.begin() + 1, cols.end() - 1);  // without the first and the last
  std::reverse(old.begin(), old.end());
  old.push_back("retired_column");
  std::string r1, r2;
  for (std::size_t c = 0; c < old.size(); ++c)
    r1 += (c ? "," : "") + std::string(old[c] == "retired_column" ? "-1" : old[c] + "_a"),
        r2 += (c ? "," : "") + std::string(old[c] == "retired_column" ? "-1" : old[c] + "_b");
  const std::string out = timeseries_under_current_columns(header(old) + "\n" + r1 + "\n" + r2 + "\n");
  std::istringstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, header(cols));
  for (const char* tag : {"_a", "_b"}) {
    ASSERT_TRUE(std::getline(in, line));
    std::vector<std::string> expect{"0"};  // the first column: not in the old file
    for (std::size_t c = 1; c + 1 < cols.size(); ++c) expect.push_back(cols[c] + tag);
    expect.push_back("0");
    EXPECT_EQ(line, header(expect));
  }
  EXPECT_FALSE(std::getline(in, line));
}
