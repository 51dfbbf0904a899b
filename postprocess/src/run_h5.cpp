#include <meltsim/postprocess/geometry_outputs.hpp>
#include <meltsim/postprocess/output_error.hpp>
#include <meltsim/postprocess/run_h5.hpp>
#include <meltsim/solver/fluid/fluid_system.hpp>

#include <hdf5.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <type_traits>
#include <sstream>
#include <stdexcept>

namespace meltsim::postprocess {

struct RunH5::File {
  hid_t id = -1;
  std::filesystem::path path;
  ~File() {
    if (id >= 0) H5Fclose(id);
  }
};

namespace {
// "cannot write FILE: why" (the system's reason for the failed write, kept in errno by HDF5's own
// write calls: "No space left on device", "File too large").
void check(herr_t status, const std::filesystem::path& file) {
  if (status < 0) throw cannot_write(file, errno);
}

// A group closed however the scope is left: a write error throws with the group open, and HDF5
// cannot close a file with open objects (it crashed at exit, closing it a second time).
struct Group {
  hid_t id;
  Group(hid_t parent, const std::string& name, const std::filesystem::path& file, bool create = true)
      : id(create ? H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : H5Gopen2(parent, name.c_str(), H5P_DEFAULT)) {
    if (id < 0) throw cannot_write(file, errno);
  }
  ~Group() { H5Gclose(id); }
  Group(const Group&) = delete;
  Group& operator=(const Group&) = delete;
};

// Closing the file closes whatever is still open in it (H5F_CLOSE_STRONG).
struct FileAccess {
  hid_t id = H5Pcreate(H5P_FILE_ACCESS);
  FileAccess() { H5Pset_fclose_degree(id, H5F_CLOSE_STRONG); }
  ~FileAccess() { H5Pclose(id); }
};

// Dataset creation: zlib (deflate 4, shuffled) in one chunk for datasets of 1024 values and more,
// contiguous below (a chunk's index costs more than it saves there).
struct Compressed {
  hid_t id = H5P_DEFAULT;
  explicit Compressed(const std::vector<hsize_t>& dims) {
    hsize_t n = 1;
    for (auto d : dims) n *= d;
    if (n < 1024) return;
    id = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(id, int(dims.size()), dims.data());
    H5Pset_shuffle(id);
    H5Pset_deflate(id, 4);
  }
  ~Compressed() {
    if (id != H5P_DEFAULT) H5Pclose(id);
  }
};

// A dataset with the given dimensions under `group`: doubles or uint32 indices.
template <class T>
void write(hid_t group, const char* name, const std::vector<hsize_t>& dims, const T* data, const std::filesystem::path& file) {
  const hid_t type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_UINT32;
  const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t set = H5Dcreate2(group, name, type, space, H5P_DEFAULT, Compressed(dims).id, H5P_DEFAULT);
  errno = 0;
  herr_t status = set < 0 ? -1 : H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  int err = errno;
  if (set >= 0 && H5Dclose(set) < 0 && status >= 0) status = -1, err = errno;  // the data may reach the file only here
  H5Sclose(space);
  errno = err;
  check(status, file);
}

std::string group_name(const char* kind, int index) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "/%s/%05d", kind, index);
  return buf;
}
}  // namespace

RunH5::RunH5(const std::filesystem::path& out_dir, const std::vector<solver::PartGeometry>& parts)
    : file_(std::make_unique<File>()), dir_(out_dir) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions with the file's name, not HDF5's stack
  file_->path = dir_ / "run.h5.part";
  create(parts);
}

RunH5::RunH5(const std::filesystem::path& out_dir, const std::vector<solver::PartGeometry>& parts,
             solver::StateArchive& resume)
    : file_(std::make_unique<File>()), dir_(out_dir) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_->path = dir_ / "run.h5.part";
  checkpoint(resume);
  // An interrupted run finished its run.h5 (renamed, with the time series): take it back.
  std::error_code ec;
  if (!std::filesystem::exists(file_->path) && std::filesystem::exists(dir_ / "run.h5"))
    std::filesystem::rename(dir_ / "run.h5", file_->path, ec);
  file_->id = H5Fopen(file_->path.string().c_str(), H5F_ACC_RDWR, FileAccess().id);
  bool whole = file_->id >= 0;
  for (const auto& e : entries_) {  // every snapshot the checkpoint knows must be there
    const std::string g = group_name("particles", e.index);
    whole = whole && H5Lexists(file_->id, g.c_str(), H5P_DEFAULT) > 0;
  }
  if (!whole) {
    if (file_->id >= 0) H5Fclose(file_->id);
    entries_.clear();
    lost_ = true;
    create(parts);
    return;
  }
  for (const auto& name : solver::TimeseriesRow::columns()) {  // finish() writes them anew
    const std::string d = "/timeseries/" + name;
    if (H5Lexists(file_->id, d.c_str(), H5P_DEFAULT) > 0) H5Ldelete(file_->id, d.c_str(), H5P_DEFAULT);
  }
  // Snapshots written after the checkpoint are written again by the resumed run.
  for (int index = entries_.empty() ? 0 : entries_.back().index + 1;; ++index) {
    bool any = false;
    for (const char* kind : {"particles", "fluid", "poses"}) {
      const std::string g = group_name(kind, index);
      if (H5Lexists(file_->id, g.c_str(), H5P_DEFAULT) > 0) H5Ldelete(file_->id, g.c_str(), H5P_DEFAULT), any = true;
    }
    if (!any) break;
  }
}

void RunH5::checkpoint(solver::StateArchive& ar) {
  const auto scope = ar.scope("h5");
  std::vector<std::array<double, 4>> entries;
  for (const auto& e : entries_) entries.push_back({e.time, double(e.index), double(e.particles), e.fluid ? 1.0 : 0.0});
  ar.array_of<double>("entries", entries, 4);
  std::size_t columns = columns_.size();
  ar.value("columns", columns);
  columns_.resize(columns);
  for (std::size_t c = 0; c < columns; ++c) ar.array("column" + std::to_string(c), columns_[c]);
  std::vector<std::int32_t> cells(cells_.begin(), cells_.end());
  std::vector<double> origin(origin_, origin_ + 3);
  ar.array("cells", cells), ar.array("origin", origin), ar.value("h", h_);
  if (ar.loading()) {
    if (cells.size() != 3 || origin.size() != 3) throw std::runtime_error("checkpoint: output/h5 is malformed");
    entries_.clear();
    for (const auto& e : entries) entries_.push_back({e[0], int(e[1]), std::size_t(e[2]), e[3] != 0});
    for (int d = 0; d < 3; ++d) cells_[d] = cells[d], origin_[d] = origin[d];
  } else if (file_->id >= 0 && H5Fflush(file_->id, H5F_SCOPE_GLOBAL) < 0) {
    const int err = errno;
    discard();
    throw cannot_write(file_->path, err);
  }
}

void RunH5::create(const std::vector<solver::PartGeometry>& parts) {
  file_->id = H5Fcreate(file_->path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, FileAccess().id);
  if (file_->id < 0) throw cannot_write(file_->path, errno);
  for (const char* g : {"/particles", "/fluid", "/parts", "/poses", "/timeseries"}) Group(file_->id, g, file_->path);
  for (const auto& part : parts) {
    const Group group(file_->id, "/parts/" + part.name, file_->path);
    std::vector<double> xyz;
    for (const auto& v : part.mesh.vertices) xyz.insert(xyz.end(), {v.x(), v.y(), v.z()});
    write(group.id, "vertices", {hsize_t(part.mesh.vertices.size()), 3}, xyz.data(), file_->path);
    write(group.id, "triangles", {hsize_t(part.mesh.triangles.size()), 3}, part.mesh.triangles.data()->data(), file_->path);
  }
}

void RunH5::row(const std::vector<double>& values) {
  // A resumed run of a version with more columns: the earlier rows get 0 in the new ones (as in timeseries.csv).
  const std::size_t rows = columns_.empty() ? 0 : columns_[0].size();
  if (columns_.size() < values.size()) columns_.resize(values.size(), std::vector<double>(rows, 0.0));
  for (std::size_t c = 0; c < values.size(); ++c) columns_[c].push_back(values[c]);
}

RunH5::~RunH5() = default;

// After a failed write HDF5 cannot vouch for the file (its metadata in memory never reached it, and
// a resume reopened such a file only to fail on it): it is removed, and a resume starts it anew.
void RunH5::discard() {
  if (file_->id >= 0) H5Fclose(file_->id);
  file_->id = -1;
  std::error_code ec;
  std::filesystem::remove(file_->path, ec);
}

void RunH5::snapshot(const solver::Snapshot& s) {
  if (file_->id < 0) return;
  try {
    write_snapshot(s);
  } catch (const OutputError&) {
    discard();
    throw;
  }
}

void RunH5::write_snapshot(const solver::Snapshot& s) {
  const auto& p = *s.particles;
  const std::size_t n = p.size();
  {  // the particles' group, closed before the fluid's
    const Group group(file_->id, group_name("particles", s.index), file_->path);
    std::vector<double> buf(3 * n);
    for (std::size_t i = 0; i < n; ++i) buf[3 * i] = p.x[i], buf[3 * i + 1] = p.y[i], buf[3 * i + 2] = p.z[i];
    write(group.id, "position", {hsize_t(n), 3}, buf.data(), file_->path);
    for (std::size_t i = 0; i < n; ++i) buf[3 * i] = p.vx[i], buf[3 * i + 1] = p.vy[i], buf[3 * i + 2] = p.vz[i];
    write(group.id, "velocity", {hsize_t(n), 3}, buf.data(), file_->path);
    buf.resize(n);
    for (std::size_t i = 0; i < n; ++i) buf[i] = 2 * p.radius[i];
    write(group.id, "diameter", {hsize_t(n)}, buf.data(), file_->path);
    write(group.id, "temperature", {hsize_t(n)}, p.temperature.data(), file_->path);
  }
  if (s.fluid) {
    const auto& f = *s.fluid;
    const auto& g = f.grid();
    cells_ = {g.nx, g.ny, g.nz}, h_ = g.h;
    for (int d = 0; d < 3; ++d) origin_[d] = g.origin[d];
    const Group group(file_->id, group_name("fluid", s.index), file_->path);
    const std::vector<hsize_t> dims = {hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};  // x fastest, as the grid
    std::vector<double> cells(g.cells());
    for (std::size_t c = 0; c < cells.size(); ++c) cells[c] = f.melt().alpha(c);
    write(group.id, "alpha_melt", dims, cells.data(), file_->path);
    write(group.id, "void_fraction", dims, f.void_fraction().data(), file_->path);
    for (std::size_t c = 0; c < cells.size(); ++c) cells[c] = f.open_fraction()[c];
    write(group.id, "open_fraction", dims, cells.data(), file_->path);
    write(group.id, "temperature", dims, f.energy().temperature().data(), file_->path);
  }
  if (!s.parts.empty()) {
    std::vector<double> poses;
    std::string names;
    for (const auto& part : s.parts) {
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) poses.push_back(part.transform(r, c));
      names += (names.empty() ? "" : ",") + part.name;
    }
    char name[32];
    std::snprintf(name, sizeof name, "/poses/%05d", s.index);
    write(file_->id, name, {hsize_t(s.parts.size()), 4, 4}, poses.data(), file_->path);
    const hid_t set = H5Dopen2(file_->id, name, H5P_DEFAULT);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, names.size() + 1);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(set, "parts", type, space, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t status = attr < 0 ? -1 : H5Awrite(attr, type, names.c_str());
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space), H5Tclose(type), H5Dclose(set);
    check(status, file_->path);
  }
  check(H5Fflush(file_->id, H5F_SCOPE_GLOBAL), file_->path);
  entries_.push_back({s.time_s, s.index, n, s.fluid != nullptr});
}

void RunH5::finish() {
  if (file_->id < 0) return;
  const auto names = solver::TimeseriesRow::columns();
  try {
    {
      const Group ts(file_->id, "/timeseries", file_->path, false);
      for (std::size_t c = 0; c < columns_.size() && c < names.size(); ++c)
        write(ts.id, names[c].c_str(), {hsize_t(columns_[c].size())}, columns_[c].data(), file_->path);
    }
    const herr_t closed = H5Fclose(file_->id);
    file_->id = -1;
    check(closed, file_->path);
  } catch (const OutputError&) {
    discard();
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(file_->path, dir_ / "run.h5", ec);
  if (ec) throw std::runtime_error("cannot write " + (dir_ / "run.h5").string() + ": " + ec.message());
  // XDMF 3: a temporal collection; per time a spatial collection of the particles (points) and
  // the fluid cells (a co-rectilinear grid, values per cell).
  std::ostringstream x;
  x << "<?xml version=\"1.0\"?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& e : entries_) {
    char idx[16];
    std::snprintf(idx, sizeof idx, "%05d", e.index);
    x << "<Grid Name=\"t" << idx << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n<Time Value=\"" << e.time
      << "\"/>\n";
    x << "<Grid Name=\"particles\"><Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << e.particles
      << "\"/>\n<Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"" << e.particles
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">run.h5:/particles/" << idx
      << "/position</DataItem></Geometry>\n";
    x << "<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\"><DataItem Dimensions=\"" << e.particles
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">run.h5:/particles/" << idx << "/velocity</DataItem></Attribute>\n";
    for (const char* a : {"diameter", "temperature"})
      x << "<Attribute Name=\"" << a << "\" Center=\"Node\"><DataItem Dimensions=\"" << e.particles
        << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">run.h5:/particles/" << idx << "/" << a
        << "</DataItem></Attribute>\n";
    x << "</Grid>\n";
    if (e.fluid) {
      const std::string cells = std::to_string(cells_[2]) + " " + std::to_string(cells_[1]) + " " + std::to_string(cells_[0]);
      const std::string nodes =
          std::to_string(cells_[2] + 1) + " " + std::to_string(cells_[1] + 1) + " " + std::to_string(cells_[0] + 1);
      x << "<Grid Name=\"fluid\"><Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << nodes << "\"/>\n"
        << "<Geometry GeometryType=\"ORIGIN_DXDYDZ\"><DataItem Dimensions=\"3\" Format=\"XML\">" << origin_[2] << " "
        << origin_[1] << " " << origin_[0] << "</DataItem><DataItem Dimensions=\"3\" Format=\"XML\">" << h_ << " " << h_
        << " " << h_ << "</DataItem></Geometry>\n";
      for (const char* a : {"alpha_melt", "void_fraction", "open_fraction", "temperature"})
        x << "<Attribute Name=\"" << a << "\" Center=\"Cell\"><DataItem Dimensions=\"" << cells
          << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">run.h5:/fluid/" << idx << "/" << a
          << "</DataItem></Attribute>\n";
      x << "</Grid>\n";
    }
    x << "</Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  write_text_atomically(dir_ / "run.xmf", x.str());
}

}  // namespace meltsim::postprocess
