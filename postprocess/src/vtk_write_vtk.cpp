#include "vtk_write.hpp"

#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataWriter.h>

#include <meltsim/postprocess/output_error.hpp>

#include <cerrno>
#include <stdexcept>

namespace meltsim::postprocess::detail {

namespace {
template <class Writer, class Data>
void write_atomically(const std::filesystem::path& file, Data* data) {
  auto tmp = file;
  tmp += ".tmp";
  vtkNew<Writer> writer;
  writer->SetFileName(tmp.string().c_str());
  writer->SetInputData(data);
  writer->SetDataModeToAppended();
  writer->SetCompressorTypeToZLib();
  errno = 0;
  // VTK reports a full disk through its error code, not always through Write()'s result.
  if (writer->Write() != 1 || writer->GetErrorCode() != 0) discard_temporary(tmp, file, errno);
  rename_into_place(tmp, file);
}
}  // namespace

void write_polydata_atomically(const std::filesystem::path& file, vtkPolyData* poly) {
  write_atomically<vtkXMLPolyDataWriter>(file, poly);
}

void write_imagedata_atomically(const std::filesystem::path& file, vtkImageData* image) {
  write_atomically<vtkXMLImageDataWriter>(file, image);
}

void write_window_png(vtkRenderWindow* window, const std::filesystem::path& file) {
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  grab->Update();
  auto tmp = file;
  tmp += ".tmp";
  vtkNew<vtkPNGWriter> png;
  png->SetFileName(tmp.string().c_str());
  png->SetInputConnection(grab->GetOutputPort());
  errno = 0;
  png->Write();
  if (png->GetErrorCode() != 0) discard_temporary(tmp, file, errno);
  rename_into_place(tmp, file);
}

}  // namespace meltsim::postprocess::detail
