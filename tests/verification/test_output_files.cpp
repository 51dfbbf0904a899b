// The files of a run read back through VTK's own readers: every particle snapshot (.vtp) and fluid
// field (.vti) the .pvd collections list, with the arrays, components and counts the run reported;
// the mesh parts (geometry.vtp, parts.pvd's multiblocks) in the pose of their motion; and run.h5
// through HDF5's own API, holding the same numbers.
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <nlohmann/json.hpp>

#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkInformation.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkCompositeDataSet.h>
#include <vtkFieldData.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkStringArray.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLMultiBlockDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <hdf5.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;

namespace {
// (time, file) of each DataSet a .pvd lists
std::vector<std::pair<double, std::string>> collection(const fs::path& pvd) {
  const std::string text = meltsim::test::slurp(pvd);
  std::vector<std::pair<double, std::string>> out;
  const std::regex entry(R"re(<DataSet timestep="([^"]+)"[^>]*file="([^"]+)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), entry); it != std::sregex_iterator(); ++it)
    out.emplace_back(std::stod((*it)[1].str()), (*it)[2].str());
  return out;
}

vtkSmartPointer<vtkPolyData> read_vtp(const fs::path& file) {
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(file.string().c_str());
  reader->Update();
  EXPECT_EQ(reader->GetErrorCode(), 0) << file;
  return reader->GetOutput();
}

// A dataset of run.h5 as doubles, with its dimensions; empty when it is missing.
struct H5Data {
  std::vector<hsize_t> dims;
  std::vector<double> values;
};
H5Data read_h5(hid_t file, const std::string& name) {
  H5Data d;
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return d;
  const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  const hid_t space = H5Dget_space(set);
  d.dims.resize(H5Sget_simple_extent_ndims(space));
  H5Sget_simple_extent_dims(space, d.dims.data(), nullptr);
  std::size_t n = 1;
  for (auto k : d.dims) n *= k;
  d.values.resize(n);
  H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data());
  H5Sclose(space), H5Dclose(set);
  return d;
}

}  // namespace

TEST(OutputFiles, SnapshotsReadBackThroughVtkReaders) {
  const fs::path out = fs::temp_directory_path() / "meltsim_output_files";
  fs::remove_all(out);
  const fs::path scene = meltsim::test::write_file("meltsim_output_files_scene", "box.json", R"({
    "geometry": {"kind": "box", "size": ["20 mm", "20 mm", "40 mm"], "walls": {"temperature": "200 degC"}},
    "particles": {"fill": {"count": 60}, "diameter": "3.5 mm", "temperature": "140 degC"},
    "material": {"base": "pp-moplen-rp210g", "latent_heat": "500 J/kg"},
    "physics": {"contact": {"youngs_modulus": "1e7 Pa"}, "fluid": {"mode": "static", "cell_size": "4 mm"}},
    "numerics": {"settle_time": "0.02 s", "end_time": "0.05 s"},
    "output": {"interval": "0.01 s"}
  })");
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(meltsim::test::slurp(out / "summary.json"));

  const auto particles = collection(out / "vtk" / "particles.pvd");
  ASSERT_GE(particles.size(), 5u);
  double last_time = -1;
  for (const auto& [time, file] : particles) {
    EXPECT_GT(time, last_time) << file;
    last_time = time;
    vtkNew<vtkXMLPolyDataReader> reader;
    reader->SetFileName((out / "vtk" / file).string().c_str());
    reader->Update();
    ASSERT_EQ(reader->GetErrorCode(), 0) << file;
    vtkPolyData* poly = reader->GetOutput();
    const vtkIdType n = poly->GetNumberOfPoints();
    EXPECT_GT(n, 0) << file;
    EXPECT_EQ(poly->GetNumberOfVerts(), n) << file;
    for (const auto& [name, components] : std::vector<std::pair<const char*, int>>{
             {"velocity", 3}, {"diameter", 1}, {"temperature", 1}, {"temperature_mean", 1}, {"id", 1}}) {
      vtkDataArray* a = poly->GetPointData()->GetArray(name);
      ASSERT_NE(a, nullptr) << file << ": " << name;
      EXPECT_EQ(a->GetNumberOfComponents(), components) << file << ": " << name;
      EXPECT_EQ(a->GetNumberOfTuples(), n) << file << ": " << name;
    }
    for (vtkIdType i = 0; i < n; ++i) {
      EXPECT_NEAR(poly->GetPointData()->GetArray("diameter")->GetTuple1(i), 3.5e-3, 1e-4);
      const double t = poly->GetPointData()->GetArray("temperature")->GetTuple1(i);
      EXPECT_TRUE(t > 400 && t < 480) << file << ": particle " << i << " at " << t << " K";
    }
    if (&file == &particles.back().second) EXPECT_EQ(n, summary["particles_final"].get<vtkIdType>());
  }

  const auto fluid = collection(out / "vtk" / "fluid.pvd");
  ASSERT_EQ(fluid.size(), particles.size());
  const auto cells = summary["fluid"]["cells"];
  const vtkIdType count = cells[0].get<vtkIdType>() * cells[1].get<vtkIdType>() * cells[2].get<vtkIdType>();
  for (const auto& [time, file] : fluid) {
    vtkNew<vtkXMLImageDataReader> reader;
    reader->SetFileName((out / "vtk" / file).string().c_str());
    reader->Update();
    ASSERT_EQ(reader->GetErrorCode(), 0) << file;
    vtkImageData* image = reader->GetOutput();
    int dims[3];
    image->GetDimensions(dims);
    for (int d = 0; d < 3; ++d) EXPECT_EQ(dims[d], cells[d].get<int>() + 1) << file;
    EXPECT_NEAR(image->GetSpacing()[0], summary["fluid"]["cell_size_m"].get<double>(), 1e-12);
    for (const char* name : {"alpha_melt", "melt_volume", "void_fraction", "open_fraction", "outlet"}) {
      vtkDataArray* a = image->GetCellData()->GetArray(name);
      ASSERT_NE(a, nullptr) << file << ": " << name;
      EXPECT_EQ(a->GetNumberOfTuples(), count) << file << ": " << name;
    }
    // the void fraction: in (0, 1] wherever the cell is open
    vtkDataArray* eps = image->GetCellData()->GetArray("void_fraction");
    vtkDataArray* open = image->GetCellData()->GetArray("open_fraction");
    for (vtkIdType c = 0; c < count; ++c)
      if (open->GetTuple1(c) > 0.5) EXPECT_TRUE(eps->GetTuple1(c) > 0 && eps->GetTuple1(c) <= 1) << file << " cell " << c;
  }

  // run.h5: the same snapshots (positions of the last one equal the .vtp's), the fluid fields and
  // the time series of timeseries.csv
  const hid_t h5 = H5Fopen((out / "run.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(h5, 0);
  char group[32];
  std::snprintf(group, sizeof group, "/particles/%05zu", particles.size() - 1);
  const H5Data position = read_h5(h5, std::string(group) + "/position");
  ASSERT_EQ(position.dims.size(), 2u);
  const auto last = read_vtp(out / "vtk" / particles.back().second);
  ASSERT_EQ(position.dims[0], hsize_t(last->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < last->GetNumberOfPoints(); ++i)
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(position.values[3 * i + d], last->GetPoint(i)[d], 1e-6);
  std::snprintf(group, sizeof group, "/fluid/%05zu", fluid.size() - 1);
  const H5Data alpha = read_h5(h5, std::string(group) + "/alpha_melt");
  ASSERT_EQ(alpha.dims.size(), 3u);
  EXPECT_EQ(alpha.dims[0] * alpha.dims[1] * alpha.dims[2], hsize_t(count));
  const auto csv = meltsim::test::read_csv(out / "timeseries.csv");
  for (const char* column : {"time_s", "molten_mass_percent", "mean_temperature_K", "heat_walls_J"}) {
    const H5Data series = read_h5(h5, std::string("/timeseries/") + column);
    ASSERT_EQ(series.values.size(), csv.at(column).size()) << column;
    for (std::size_t r = 0; r < series.values.size(); ++r)
      EXPECT_NEAR(series.values[r], csv.at(column)[r], 1e-9 * std::abs(csv.at(column)[r]) + 1e-300) << column << " row " << r;
  }
  H5Fclose(h5);
}

// A scene of two STL parts, a floor at rest and a paddle turning at 60 rpm: geometry.vtp holds both
// in the body frame; every multiblock of parts.pvd holds the floor's one file and the paddle in the
// pose of its rotation (points and field data agree, the angle grows at 2 pi rad/s); run.h5 has
// the meshes and the same poses; the heat per part adds up to the run's wall heat.
TEST(OutputFiles, MeshPartsReadBackInTheirPose) {
  const fs::path dir = fs::temp_directory_path() / "meltsim_output_parts";
  fs::remove_all(dir);
  const fs::path scene = meltsim::test::floor_and_paddle_scene(dir, R"({"enabled": false})");
  const fs::path out = dir / "out";
  const auto r = meltsim::test::run("run " + scene.string() + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const auto body = read_vtp(out / "vtk" / "geometry.vtp");
  ASSERT_EQ(body->GetNumberOfPolys(), 24);
  auto* names = vtkStringArray::SafeDownCast(body->GetFieldData()->GetAbstractArray("part_names"));
  ASSERT_NE(names, nullptr);
  ASSERT_EQ(names->GetNumberOfValues(), 2);
  EXPECT_EQ(names->GetValue(1), "paddle");
  ASSERT_NE(body->GetCellData()->GetArray("part"), nullptr);
  const vtkIdType paddle_first = body->GetNumberOfPoints() / 2;  // both boxes: 8 vertices each

  const auto frames = collection(out / "vtk" / "parts.pvd");
  ASSERT_EQ(frames.size(), collection(out / "vtk" / "particles.pvd").size());
  ASSERT_GE(frames.size(), 5u);
  const hid_t h5 = H5Fopen((out / "run.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(h5, 0);
  const H5Data h5_vertices = read_h5(h5, "/parts/paddle/vertices");
  ASSERT_EQ(h5_vertices.values.size(), 24u);
  double last_angle = 0, last_time = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::string text = meltsim::test::slurp(out / "vtk" / frames[f].second);
    EXPECT_NE(text.find("file=\"parts/floor.vtp\""), std::string::npos) << frames[f].second << ": the floor is written once";
    vtkNew<vtkXMLMultiBlockDataReader> reader;
    reader->SetFileName((out / "vtk" / frames[f].second).string().c_str());
    reader->Update();
    ASSERT_EQ(reader->GetErrorCode(), 0) << frames[f].second;
    auto* blocks = vtkMultiBlockDataSet::SafeDownCast(reader->GetOutput());
    ASSERT_NE(blocks, nullptr);
    ASSERT_EQ(blocks->GetNumberOfBlocks(), 2u);
    EXPECT_STREQ(blocks->GetMetaData(1u)->Get(vtkCompositeDataSet::NAME()), "paddle");
    auto* paddle = vtkPolyData::SafeDownCast(blocks->GetBlock(1));
    ASSERT_NE(paddle, nullptr);
    ASSERT_EQ(paddle->GetNumberOfPoints(), 8);
    ASSERT_EQ(paddle->GetNumberOfPolys(), 12);
    vtkDataArray* T = paddle->GetFieldData()->GetArray("transform");
    ASSERT_NE(T, nullptr);
    ASSERT_EQ(T->GetNumberOfComponents(), 16);
    double m[16];
    T->GetTuple(0, m);
    for (vtkIdType i = 0; i < 8; ++i) {  // the file's points are the body points in this pose
      const double* b = body->GetPoint(paddle_first + i);
      for (int d = 0; d < 3; ++d)
        EXPECT_NEAR(paddle->GetPoint(i)[d], m[4 * d] * b[0] + m[4 * d + 1] * b[1] + m[4 * d + 2] * b[2] + m[4 * d + 3], 1e-7);
      for (int d = 0; d < 3; ++d) EXPECT_NEAR(h5_vertices.values[3 * i + d], b[d], 1e-7);  // float points in the .vtp
    }
    const double angle = std::atan2(m[4], m[0]);  // about z
    if (f > 0) {
      double turned = angle - last_angle;
      if (turned < -M_PI) turned += 2 * M_PI;
      EXPECT_NEAR(turned, 2 * M_PI * (frames[f].first - last_time), 1e-3) << frames[f].second;
    }
    last_angle = angle, last_time = frames[f].first;
    char pose[32];
    std::snprintf(pose, sizeof pose, "/poses/%05zu", f);
    const H5Data poses = read_h5(h5, pose);
    ASSERT_EQ(poses.values.size(), 32u) << pose;  // 2 parts x 4 x 4
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(poses.values[16 + k], m[k], 1e-12) << pose;
  }
  H5Fclose(h5);

  const auto summary = nlohmann::json::parse(meltsim::test::slurp(out / "summary.json"));
  const auto csv = meltsim::test::read_csv(out / "timeseries.csv");
  const double wall_heat = csv.at("heat_walls_J").back();
  ASSERT_GT(wall_heat, 0);
  const double parts = summary["heat_by_part"]["floor"]["conduction_J"].get<double>() +
                       summary["heat_by_part"]["paddle"]["conduction_J"].get<double>();
  EXPECT_NEAR(parts, wall_heat, 1e-6 * wall_heat);
  EXPECT_GT(summary["heat_by_part"]["paddle"]["conduction_J"].get<double>(), 0);
}
