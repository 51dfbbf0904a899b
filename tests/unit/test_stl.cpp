#include <meltsim/geometry/stl.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

using namespace meltsim::geometry;
namespace fs = std::filesystem;

namespace {

// A fresh directory per test, removed afterwards (tests may run in parallel under ctest).
class StlIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("meltsim_stl_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path file(const std::string& name) const { return dir_ / name; }
  fs::path write(const std::string& name, const std::string& bytes) const {
    std::ofstream(file(name), std::ios::binary) << bytes;
    return file(name);
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  // The file must be refused with a message naming it, the position, and what is wrong.
  void expect_refused(const std::string& name, const std::string& bytes, const std::string& position,
                      const std::string& what) const {
    expect_refused(write(name, bytes), position, what);
  }
  static void expect_refused(const fs::path& p, const std::string& position, const std::string& what) {
    try {
      read_stl(p);
      ADD_FAILURE() << p << " was accepted";
    } catch (const StlError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(p.filename().string() + ": " + position + ": "), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  }

  fs::path dir_;
};

// Outward-oriented unit cube [0,1]^3, 8 vertices, 12 triangles.
TriangleMesh unit_cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// Same topology, coordinates that float32 cannot hold exactly.
TriangleMesh odd_box() {
  TriangleMesh m = unit_cube();
  for (auto& v : m.vertices) v = Vec3(0.1, -0.2, 0.3) + v.cwiseProduct(Vec3(0.0123, 0.0456, 0.0789));
  return m;
}

// Welding renumbers vertices, but keeps triangle order and the vertex order within a triangle.
void expect_same(const TriangleMesh& a, const TriangleMesh& b, double tolerance) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t t = 0; t < a.size(); ++t)
    for (int v = 0; v < 3; ++v)
      EXPECT_LE((a.vertices[a.triangles[t][v]] - b.vertices[b.triangles[t][v]]).norm(), tolerance)
          << "triangle " << t << " vertex " << v;
}

// Hand-written binary STL: header, count, then triangles of (normal, 3 vertices, attribute).
std::string binary_stl(std::uint32_t count, const std::vector<std::array<float, 9>>& triangles,
                       const std::string& header = "test") {
  std::string out = header;
  out.resize(80, ' ');
  out.append(reinterpret_cast<const char*>(&count), 4);  // the test host is little-endian (x86-64)
  for (const auto& t : triangles) {
    const float normal[3] = {0, 0, 1};
    out.append(reinterpret_cast<const char*>(normal), 12);
    out.append(reinterpret_cast<const char*>(t.data()), 36);
    out.append(2, '\0');
  }
  return out;
}
const std::array<float, 9> tri{0, 0, 0, 1, 0, 0, 0, 1, 0};

const std::string ascii_facet =
    "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n"
    "      vertex 0 1 0\n    endloop\n  endfacet\n";

}  // namespace

TEST_F(StlIo, BinaryRoundTripUnitCube) {
  const TriangleMesh cube = unit_cube();
  write_stl(file("cube.stl"), cube, StlFormat::binary);
  EXPECT_EQ(fs::file_size(file("cube.stl")), 84u + 50u * 12u);
  EXPECT_FALSE(fs::exists(file("cube.stl.tmp")));
  const TriangleMesh back = read_stl(file("cube.stl"));
  expect_same(cube, back, 0);
  EXPECT_NEAR(back.signed_volume(), 1.0, 1e-12);
}

TEST_F(StlIo, BinaryRoundTripWithinFloatPrecision) {
  const TriangleMesh box = odd_box();
  write_stl(file("box.stl"), box, StlFormat::binary);
  // float32 keeps 24 bits: relative error <= 2^-24 of coordinates below 0.5.
  expect_same(box, read_stl(file("box.stl")), std::sqrt(3.0) * 0.5 * std::ldexp(1.0, -24));
}

TEST_F(StlIo, AsciiRoundTrip) {
  const TriangleMesh box = odd_box();
  write_stl(file("box.stl"), box, StlFormat::ascii, "my part");
  const std::string text = slurp(file("box.stl"));
  EXPECT_EQ(text.rfind("solid my_part\n", 0), 0u);
  EXPECT_NE(text.find("endsolid my_part\n"), std::string::npos);
  expect_same(box, read_stl(file("box.stl")), std::sqrt(3.0) * 0.5 * std::ldexp(1.0, -24));
  write_stl(file("cube.stl"), unit_cube(), StlFormat::ascii);
  expect_same(unit_cube(), read_stl(file("cube.stl")), 0);
}

TEST_F(StlIo, OutputIsDeterministic) {
  for (auto format : {StlFormat::binary, StlFormat::ascii}) {
    write_stl(file("a.stl"), odd_box(), format);
    write_stl(file("b.stl"), odd_box(), format);
    EXPECT_EQ(slurp(file("a.stl")), slurp(file("b.stl")));
  }
}

TEST_F(StlIo, OverwritesAtomicallyAndReportsWriteErrors) {
  write_stl(file("cube.stl"), unit_cube(), StlFormat::ascii);
  write_stl(file("cube.stl"), unit_cube(), StlFormat::binary);  // replaces the ASCII file
  EXPECT_EQ(fs::file_size(file("cube.stl")), 84u + 50u * 12u);
  const fs::path nowhere = file("no_such_dir") / "cube.stl";
  try {
    write_stl(nowhere, unit_cube(), StlFormat::binary);
    ADD_FAILURE() << "write into a missing directory succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(file("no_such_dir")));
}

TEST_F(StlIo, BinaryHeaderStartingWithSolidIsStillBinary) {
  const TriangleMesh m = read_stl(write("solid.stl", binary_stl(1, {tri}, "solid trap")));
  EXPECT_EQ(m.size(), 1u);
  EXPECT_EQ(m.vertices[m.triangles[0][1]], Vec3(1, 0, 0));
}

TEST_F(StlIo, AcceptsLooseAsciiLayout) {
  // CRLF, tabs, blank lines, '+' exponents, a name after endsolid, two solids in one file.
  std::string facet = "facet normal 0 0 1\r\n\touter loop\r\n vertex +1e+0 0 0\r\n vertex 0 1 0\r\n"
                      "\r\n vertex 0 0 1\r\n endloop\r\nendfacet\r\n";
  const TriangleMesh m = read_stl(write("loose.stl", "solid a\r\n" + facet + "endsolid a\r\nsolid b\n" +
                                                        ascii_facet + "endsolid\n"));
  EXPECT_EQ(m.size(), 2u);
  EXPECT_EQ(m.vertices[m.triangles[0][0]], Vec3(1, 0, 0));
}

TEST_F(StlIo, RefusesMissingFile) { expect_refused(file("missing.stl"), "byte 0", "file not found"); }
TEST_F(StlIo, RefusesEmptyFile) { expect_refused("empty.stl", "", "byte 0", "empty"); }
TEST_F(StlIo, RefusesHeaderOnly) {
  expect_refused("header.stl", std::string(80, '\x01'), "byte 80", "file ends inside the 84-byte header");
}
TEST_F(StlIo, RefusesBinaryWithoutTriangles) { expect_refused("zero.stl", binary_stl(0, {}), "byte 80", "no triangles"); }
TEST_F(StlIo, RefusesTruncatedBinary) {
  const std::string full = binary_stl(12, std::vector<std::array<float, 9>>(12, tri));
  expect_refused("cut.stl", full.substr(0, 84 + 3 * 50 + 20), "byte 254", "file ends inside triangle 4 of 12");
}
TEST_F(StlIo, RefusesWrongTriangleCount) {
  expect_refused("count.stl", binary_stl(2, {tri, tri, tri}), "byte 80", "header says 2 triangles");
}
TEST_F(StlIo, RefusesAbsurdTriangleCountBeforeAllocating) {
  expect_refused("huge.stl", binary_stl(0xFFFFFFFFu, {tri}), "byte 80", "header says 4294967295 triangles");
}
TEST_F(StlIo, RefusesBinaryNaN) {
  auto bad = tri;
  bad[4] = std::nanf("");  // second vertex, y: byte 84 + 12 + 12 + 4
  expect_refused("nan.stl", binary_stl(2, {tri, bad}), "byte " + std::to_string(134 + 28),
                 "non-finite coordinate in triangle 2");
}
// Found by fuzz_stl: a finite coordinate too large for the weld grid overflowed its 64-bit keys.
TEST_F(StlIo, RefusesBinaryCoordinateBeyondTheWeldRange) {
  auto far = tri;
  far[8] = 1e30f;  // third vertex, z: byte 134 + 12 + 32
  expect_refused("far.stl", binary_stl(2, {tri, far}), "byte " + std::to_string(134 + 44),
                 "coordinate 1e+30 is out of range");
}
TEST_F(StlIo, RefusesAsciiCoordinateBeyondTheWeldRange) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.replace(text.find("vertex 0 1 0"), 12, "vertex 0 1 -5e9");
  expect_refused("far.stl", text, "line 6", "coordinate -5e+09 is out of range");
}
TEST_F(StlIo, RefusesAsciiMissingEndloop) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.erase(text.find("    endloop\n"), 12);
  expect_refused("endloop.stl", text, "line 7", "expected 'endloop', got 'endfacet'");
}
TEST_F(StlIo, RefusesAsciiBadNumber) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.replace(text.find("vertex 1 0 0"), 12, "vertex 1 0 0x3");
  expect_refused("number.stl", text, "line 5", "bad number '0x3'");
}
TEST_F(StlIo, RefusesAsciiNaN) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.replace(text.find("vertex 0 1 0"), 12, "vertex 0 nan 0");
  expect_refused("nan.stl", text, "line 6", "non-finite coordinate 'nan'");
}
TEST_F(StlIo, RefusesAsciiFacetWithoutNormal) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.replace(text.find("facet normal 0 0 1"), 18, "facet");
  expect_refused("normal.stl", text, "line 2", "expected 'facet normal nx ny nz', got 'facet'");
}
TEST_F(StlIo, RefusesAsciiTwoVertices) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.erase(text.find("      vertex 0 1 0\n"), 19);
  expect_refused("two.stl", text, "line 6", "loop has 2 vertices");
}
TEST_F(StlIo, RefusesAsciiFourVertices) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.insert(text.find("    endloop"), "      vertex 1 1 0\n");
  expect_refused("four.stl", text, "line 7", "more than 3 vertices");
}
TEST_F(StlIo, RefusesAsciiMisspelledVertex) {
  std::string text = "solid x\n" + ascii_facet + "endsolid x\n";
  text.replace(text.find("vertex 1 0 0"), 12, "vertx 1 2 3");
  expect_refused("vertx.stl", text, "line 5", "expected 'vertex x y z', got 'vertx 1 2 3'");
}
TEST_F(StlIo, RefusesAsciiWithoutEndsolid) {
  expect_refused("open.stl", "solid x\n" + ascii_facet, "line 8", "file ends before 'endsolid'");
}
TEST_F(StlIo, RefusesAsciiWithoutTriangles) {
  expect_refused("nothing.stl", "solid x\nendsolid x\n", "line 2", "no triangles");
}
TEST_F(StlIo, RefusesTextAfterEndsolid) {
  expect_refused("trailing.stl", "solid x\n" + ascii_facet + "endsolid x\ngarbage\n", "line 10",
                 "expected 'solid name', got 'garbage'");
}
