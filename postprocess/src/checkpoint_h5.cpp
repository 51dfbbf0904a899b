#include <meltsim/postprocess/checkpoint_file.hpp>
#include <meltsim/postprocess/output_error.hpp>

#include <hdf5.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <stdexcept>

namespace meltsim::postprocess {

using solver::StateArchive;
namespace fs = std::filesystem;

namespace {

hid_t native(StateArchive::Type t) {
  switch (t) {
    case StateArchive::Type::f64: return H5T_NATIVE_DOUBLE;
    case StateArchive::Type::f32: return H5T_NATIVE_FLOAT;
    case StateArchive::Type::i32: return H5T_NATIVE_INT32;
    case StateArchive::Type::u32: return H5T_NATIVE_UINT32;
    case StateArchive::Type::u64: return H5T_NATIVE_UINT64;
    case StateArchive::Type::u8: return H5T_NATIVE_UINT8;
  }
  return H5T_NATIVE_DOUBLE;
}

bool type_of(hid_t type, StateArchive::Type& out) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (cls == H5T_FLOAT) {
    if (size == 8) return out = StateArchive::Type::f64, true;
    if (size == 4) return out = StateArchive::Type::f32, true;
  } else if (cls == H5T_INTEGER) {
    const bool sign = H5Tget_sign(type) == H5T_SGN_2;
    if (size == 4 && sign) return out = StateArchive::Type::i32, true;
    if (size == 4 && !sign) return out = StateArchive::Type::u32, true;
    if (size == 8 && !sign) return out = StateArchive::Type::u64, true;
    if (size == 1 && !sign) return out = StateArchive::Type::u8, true;
  }
  return false;
}

std::size_t element_size(StateArchive::Type t) {
  switch (t) {
    case StateArchive::Type::f64: case StateArchive::Type::u64: return 8;
    case StateArchive::Type::f32: case StateArchive::Type::i32: case StateArchive::Type::u32: return 4;
    case StateArchive::Type::u8: return 1;
  }
  return 8;
}

std::string dataset_name(std::string key) {
  std::replace(key.begin(), key.end(), '/', '.');
  return key;
}

struct Reading {
  std::map<std::string, StateArchive::Entry> entries;
  std::string error;
};

herr_t read_one(hid_t file, const char* name, const H5L_info_t*, void* data) {
  auto& r = *static_cast<Reading*>(data);
  const hid_t set = H5Dopen2(file, name, H5P_DEFAULT);
  if (set < 0) return r.error = std::string("unreadable dataset ") + name, -1;
  const hid_t type = H5Dget_type(set), space = H5Dget_space(set);
  StateArchive::Entry e;
  herr_t status = -1;
  if (type_of(type, e.type) && H5Sget_simple_extent_ndims(space) == 1) {
    hsize_t n = 0;
    H5Sget_simple_extent_dims(space, &n, nullptr);
    e.count = std::size_t(n);
    e.bytes.resize(e.count * element_size(e.type));
    status = e.count ? H5Dread(set, native(e.type), H5S_ALL, H5S_ALL, H5P_DEFAULT, e.bytes.data()) : 0;
  }
  H5Sclose(space), H5Tclose(type), H5Dclose(set);
  if (status < 0) return r.error = std::string("unreadable dataset ") + name, -1;
  std::string key = name;
  std::replace(key.begin(), key.end(), '.', '/');
  r.entries[key] = std::move(e);
  return 0;
}

void sync_file(const fs::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY);
  if (fd >= 0) ::fsync(fd), ::close(fd);
}

}  // namespace

fs::path write_checkpoint(const fs::path& run_dir, std::size_t step, const StateArchive& state, int keep) {
  const fs::path dir = run_dir / "checkpoints";
  std::error_code ec;
  fs::create_directories(dir, ec);
  char name[64];
  std::snprintf(name, sizeof name, "checkpoint_%010zu.h5", step);
  const fs::path file = dir / name, tmp = dir / (std::string(name) + ".tmp");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  errno = 0;
  const hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw cannot_write(file, errno);
  bool ok = true;
  for (const auto& [key, e] : state.entries()) {
    const hsize_t n = e.count;
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t set = H5Dcreate2(f, dataset_name(key).c_str(), native(e.type), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ok = ok && set >= 0 && (n == 0 || H5Dwrite(set, native(e.type), H5S_ALL, H5S_ALL, H5P_DEFAULT, e.bytes.data()) >= 0);
    if (set >= 0) H5Dclose(set);
    H5Sclose(space);
    if (!ok) break;
  }
  int err = ok ? 0 : errno;
  if (H5Fclose(f) < 0 && ok) ok = false, err = errno;
  if (!ok) discard_temporary(tmp, file, err);
  sync_file(tmp);
  rename_into_place(tmp, file);
  sync_file(dir);
  const auto all = list_checkpoints(run_dir);
  for (std::size_t k = std::size_t(std::max(keep, 1)); k < all.size(); ++k) fs::remove(all[k], ec);
  return file;
}

std::vector<fs::path> list_checkpoints(const fs::path& run_dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::directory_iterator it(run_dir / "checkpoints", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string n = it->path().filename().string();
    if (n.rfind("checkpoint_", 0) == 0 && it->path().extension() == ".h5") out.push_back(it->path());
  }
  std::sort(out.begin(), out.end(), [](const fs::path& a, const fs::path& b) { return a.filename() > b.filename(); });
  return out;
}

StateArchive read_checkpoint(const fs::path& file) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(file.string() + ": not a readable checkpoint");
  Reading r;
  const herr_t status = H5Literate(f, H5_INDEX_NAME, H5_ITER_INC, nullptr, read_one, &r);
  H5Fclose(f);
  if (status < 0) throw std::runtime_error(file.string() + ": " + (r.error.empty() ? "not a readable checkpoint" : r.error));
  return StateArchive(std::move(r.entries));
}

}  // namespace meltsim::postprocess
