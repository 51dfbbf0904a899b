#include "vtk_write.hpp"

#include <vtkNew.h>
#include <vtkXMLPolyDataWriter.h>

#include <stdexcept>

namespace meltsim::postprocess::detail {

void write_polydata_atomically(const std::filesystem::path& file, vtkPolyData* poly) {
  auto tmp = file;
  tmp += ".tmp";
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(tmp.string().c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToAppended();
  writer->SetCompressorTypeToZLib();
  if (writer->Write() != 1) {
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot write " + file.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
  }
}

}  // namespace meltsim::postprocess::detail
