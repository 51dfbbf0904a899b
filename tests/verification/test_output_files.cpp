// The files of a run read back through VTK's own readers: every particle snapshot (.vtp) and fluid
// field (.vti) the .pvd collections list, with the arrays, components and counts the run reported.
#include "../support/files.hpp"
#include "../support/run_command.hpp"

#include <nlohmann/json.hpp>

#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>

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
}
