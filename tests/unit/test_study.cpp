// Study files (issue 7): expansion order, case names, threads per case, Slurm array ranges.
#include "../support/files.hpp"

#include <meltsim/studies/case_name.hpp>
#include <meltsim/studies/runner.hpp>
#include <meltsim/studies/slurm_export.hpp>
#include <meltsim/studies/study.hpp>

#include <gtest/gtest.h>

using namespace meltsim::studies;
using nlohmann::json;

namespace {
Study study_of(const std::string& text) {
  meltsim::test::write_file("meltsim_unit_study", "scene.json", "{}");
  return load_study(meltsim::test::write_file("meltsim_unit_study", "study.json", text));
}
}  // namespace

TEST(Study, GridVariesTheFirstKeySlowestThenTheZipRows) {
  const auto s = study_of(R"({"scene": "scene.json", "set": {"numerics.end_time": "1 s"},
    "grid": {"geometry.ring.rpm": [1, 2], "geometry.ring.grooves.count": [0, 8, 17]},
    "zip": {"a.x": [1, 2], "b.x": ["p", "q"]}})");
  ASSERT_EQ(s.cases.size(), 2u * 3u * 2u);
  ASSERT_EQ(s.parameters.size(), 4u);
  EXPECT_EQ(s.parameters[1].key, "geometry.ring.grooves.count");  // the file's order, not sorted
  EXPECT_EQ(s.cases[0].values, (std::vector<json>{1, 0, 1, "p"}));
  EXPECT_EQ(s.cases[1].values, (std::vector<json>{1, 0, 2, "q"}));
  EXPECT_EQ(s.cases[2].values, (std::vector<json>{1, 8, 1, "p"}));
  EXPECT_EQ(s.cases[11].values, (std::vector<json>{2, 17, 2, "q"}));
  EXPECT_EQ(s.cases[11].index, 11u);
  EXPECT_EQ(s.cases[1].overrides,
            (std::vector<std::string>{"numerics.end_time=\"1 s\"", "geometry.ring.rpm=1", "geometry.ring.grooves.count=0",
                                      "a.x=2", "b.x=\"q\""}));
  EXPECT_EQ(s.cases[0].name, "rpm-1_count-0_a.x-1_b.x-p");
  EXPECT_EQ(s.base_scene.filename(), "scene.json");
  EXPECT_TRUE(s.base_scene.is_absolute());
}

TEST(Study, LabelsNameTheFolders) {
  const auto s = study_of(R"({"scene": "scene.json", "labels": {"geometry.ring.grooves.count": "grooves"},
    "grid": {"geometry.ring.grooves.count": [8], "geometry.ring.rpm": ["2 rpm"]}})");
  EXPECT_EQ(s.cases[0].name, "grooves-8_rpm-2rpm");
}

TEST(Study, DefaultLabelsAreTheShortestUniqueTails) {
  EXPECT_EQ(default_labels({"geometry.ring.temperature", "geometry.stamp.temperature", "geometry.ring.rpm"}),
            (std::vector<std::string>{"ring.temperature", "stamp.temperature", "rpm"}));
  EXPECT_EQ(value_text(json("5e-6 s")), "5e-6s");
  EXPECT_EQ(value_text(json("0.2 W/(m K)")), "0.2W__mK_");
  EXPECT_EQ(value_text(json::array({0, 0, -9.81})), "_0_0_-9.81_");
}

TEST(Study, BadStudyFiles) {
  auto message = [](const std::string& text) {
    try {
      study_of(text);
    } catch (const StudyError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"grid": {"a": [1]}})").find("scene"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "scene.json"})").find("nothing to vary"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "scene.json", "grid": {"a": 1}})").find("grid.a: expected a list"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "scene.json", "grid": {"a": [1]}, "zip": {"a": [2]}})").find("a: varied twice"),
            std::string::npos);
  EXPECT_NE(message(R"({"scene": "scene.json", "grdi": {"a": [1]}})").find("grdi: unknown key"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "scene.json", "grid": {"a": ["2 mm", "2mm"]}})").find("same folder name 'a-2mm'"),
            std::string::npos);
  EXPECT_NE(message(R"({"scene": "scene.json", "grid": {"a": [1]}, "labels": {"b": "x"}})").find("labels.b: not a varied key"),
            std::string::npos);
}

TEST(Study, ThreadsPerCaseDoNotOversubscribe) {
  EXPECT_EQ(threads_per_case(0, 2, 8), 4);
  EXPECT_EQ(threads_per_case(0, 3, 8), 2);
  EXPECT_EQ(threads_per_case(0, 16, 8), 1);
  EXPECT_EQ(threads_per_case(3, 16, 8), 3);  // given: as given
}

TEST(Study, SlurmArrayRanges) {
  EXPECT_EQ(index_ranges({0, 1, 2, 3}), "0-3");
  EXPECT_EQ(index_ranges({0, 2, 3, 4, 7, 9, 10}), "0,2-4,7,9-10");
  EXPECT_EQ(index_ranges({5}), "5");
}
