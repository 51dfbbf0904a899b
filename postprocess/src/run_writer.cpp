#include <meltsim/postprocess/geometry_outputs.hpp>
#include <meltsim/postprocess/run_writer.hpp>
#include <meltsim/postprocess/checkpoint_file.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace meltsim::postprocess {

namespace {
// "a\nb\n" -> {"a", "b"}: the file names a checkpoint keeps as one text; exactly `count` of them.
std::vector<std::string> split_lines(const std::string& text, std::size_t count, const char* what) {
  std::vector<std::string> out;
  for (std::size_t from = 0; out.size() < count;) {
    const std::size_t end = text.find('\n', from);
    if (end == std::string::npos) throw std::runtime_error(std::string("checkpoint: output/") + what + " is malformed");
    out.push_back(text.substr(from, end - from));
    from = end + 1;
  }
  return out;
}

std::vector<std::string> split(const std::string& line, char by) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string item; std::getline(in, item, by);) out.push_back(item);
  return out;
}

}  // namespace

// So that a resumed run's file has one header when the checkpoint's version wrote other columns.
std::string timeseries_under_current_columns(const std::string& csv) {
  const auto cols = solver::TimeseriesRow::columns();
  std::string header;
  for (std::size_t c = 0; c < cols.size(); ++c) header += (c ? "," : "") + cols[c];
  std::istringstream in(csv);
  std::string first;
  std::getline(in, first);
  if (first == header) return csv;
  const auto old = split(first, ',');
  std::string out = header + "\n";
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    const auto values = split(line, ',');
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const auto at = std::find(old.begin(), old.end(), cols[c]) - old.begin();
      out += (c ? "," : "") + (std::size_t(at) < values.size() ? values[std::size_t(at)] : std::string("0"));
    }
    out += "\n";
  }
  return out;
}

namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
}  // namespace

RunWriter::RunWriter(const std::filesystem::path& out_dir, const solver::Scene& scene,
                     const std::vector<solver::PartGeometry>& parts, solver::StateArchive* resume)
    : dir_(out_dir), parts_(parts), part_file_(parts.size()), part_pose_(parts.size(), Eigen::Matrix4d::Zero()) {
  vtk_ = scene.resolved["output"]["vtk"];
  if (vtk_) std::filesystem::create_directories(dir_ / "vtk");
  if (vtk_ && !parts_.empty()) {
    std::filesystem::create_directories(dir_ / "vtk" / "parts");
    write_parts_vtp(dir_ / "vtk" / "geometry.vtp", parts_);
  }
  if (resume) {
    const auto scope = resume->scope("output");
    state(*resume);
    if (scene.resolved["output"]["hdf5"].get<bool>()) {
      h5_ = std::make_unique<RunH5>(dir_, parts_, *resume);
      if (h5_->lost())
        resume_warnings_.push_back("run.h5.part was missing or unreadable (the run stopped while writing it): run.h5 "
                                   "holds the snapshots from the resume on; vtk/ has them all");
    }
    // The files as they were at the checkpoint (the resumed run writes the later ones again).
    csv_ = timeseries_under_current_columns(csv_);
    write_text_atomically(dir_ / "timeseries.csv", csv_);
    if (vtk_) {
      write_collection("particles.pvd", snapshots_);
      if (!fluid_snapshots_.empty()) write_collection("fluid.pvd", fluid_snapshots_);
      if (!parts_.empty()) write_collection("parts.pvd", part_snapshots_);
    }
    return;
  }
  if (scene.resolved["output"]["hdf5"].get<bool>()) h5_ = std::make_unique<RunH5>(dir_, parts_);
  write_text_atomically(dir_ / "scene.resolved.json", scene.resolved.dump(2) + "\n");
  const auto cols = solver::TimeseriesRow::columns();
  for (std::size_t c = 0; c < cols.size(); ++c) csv_ += (c ? "," : "") + cols[c];
  csv_ += "\n";
}

void RunWriter::state(solver::StateArchive& ar) {
  ar.text("timeseries_csv", csv_);
  const auto files = [&](const std::string& name, std::vector<std::pair<double, std::string>>& list) {
    std::vector<double> times;
    std::string names;
    for (const auto& [t, f] : list) times.push_back(t), names += f + "\n";
    ar.array(name + "_times", times);
    ar.text(name + "_files", names);
    if (!ar.loading()) return;
    const auto files = split_lines(names, times.size(), name.c_str());
    list.clear();
    for (std::size_t k = 0; k < times.size(); ++k) list.emplace_back(times[k], files[k]);
  };
  files("particles", snapshots_), files("fluid", fluid_snapshots_), files("parts", part_snapshots_);
  std::string part_files;
  for (const auto& f : part_file_) part_files += f + "\n";
  ar.text("part_files", part_files);
  std::vector<Eigen::Matrix4d> poses = part_pose_;
  ar.array_of<double>("part_poses", poses, 16);
  if (ar.loading()) {
    if (poses.size() != parts_.size()) throw std::runtime_error("checkpoint: output/part_poses does not fit the scene");
    part_pose_ = poses;
    part_file_ = split_lines(part_files, parts_.size(), "part_files");
  }
}

void RunWriter::checkpoint(solver::StateArchive& ar) {
  {
    const auto scope = ar.scope("output");
    state(ar);
    if (h5_) h5_->checkpoint(ar);
  }
  write_checkpoint(dir_, std::size_t(ar.number("dem/steps")), ar);
}

void RunWriter::row(const solver::TimeseriesRow& row) {
  const auto v = row.values();
  if (h5_) h5_->row(v);
  for (std::size_t c = 0; c < v.size(); ++c) csv_ += (c ? "," : "") + number(v[c]);
  csv_ += "\n";
  write_text_atomically(dir_ / "timeseries.csv", csv_);
}

void RunWriter::write_collection(const std::string& name, const std::vector<std::pair<double, std::string>>& files) {
  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  for (const auto& [t, f] : files)
    pvd << "    <DataSet timestep=\"" << number(t) << "\" part=\"0\" file=\"" << f << "\"/>\n";
  pvd << "  </Collection>\n</VTKFile>\n";
  write_text_atomically(dir_ / "vtk" / name, pvd.str());
}

// A part at rest is written once and a moving one only when its pose changed: the ring of the
// apparatus is 78 000 triangles, the particles a few hundred points.
void RunWriter::write_parts(const solver::Snapshot& s) {
  char name[64];
  std::snprintf(name, sizeof name, "parts_%05d.vtm", s.index);
  std::ostringstream vtm;
  vtm << "<?xml version=\"1.0\"?>\n<VTKFile type=\"vtkMultiBlockDataSet\" version=\"1.0\">\n  <vtkMultiBlockDataSet>\n";
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const auto& part = parts_[k];
    const auto pose = std::find_if(s.parts.begin(), s.parts.end(), [&](const auto& p) { return p.name == part.name; });
    const Eigen::Matrix4d T = pose == s.parts.end() ? Eigen::Matrix4d::Identity() : pose->transform;
    const bool moving = pose != s.parts.end() && pose->moving;
    if (part_file_[k].empty() || (moving && T != part_pose_[k])) {
      char file[160];
      if (moving) std::snprintf(file, sizeof file, "parts/%s_%05d.vtp", part.name.c_str(), s.index);
      else std::snprintf(file, sizeof file, "parts/%s.vtp", part.name.c_str());
      write_part_vtp(dir_ / "vtk" / file, part, T);
      part_file_[k] = file, part_pose_[k] = T;
    }
    vtm << "    <DataSet index=\"" << k << "\" name=\"" << part.name << "\" file=\"" << part_file_[k] << "\"/>\n";
  }
  vtm << "  </vtkMultiBlockDataSet>\n</VTKFile>\n";
  write_text_atomically(dir_ / "vtk" / name, vtm.str());
  part_snapshots_.emplace_back(s.time_s, name);
  write_collection("parts.pvd", part_snapshots_);
}

void RunWriter::snapshot(const solver::Snapshot& s) {
  if (h5_) h5_->snapshot(s);
  if (!vtk_) return;
  if (!parts_.empty()) write_parts(s);
  char name[64];
  std::snprintf(name, sizeof name, "particles_%05d.vtp", s.index);
  write_particles_vtp(dir_ / "vtk" / name, s);
  snapshots_.emplace_back(s.time_s, name);
  write_collection("particles.pvd", snapshots_);
  if (s.fluid) {
    std::snprintf(name, sizeof name, "fluid_%05d.vti", s.index);
    write_fluid_vti(dir_ / "vtk" / name, *s.fluid);
    fluid_snapshots_.emplace_back(s.time_s, name);
    write_collection("fluid.pvd", fluid_snapshots_);
  }
}

void RunWriter::finish(const solver::RunSummary& summary, const solver::Snapshot& s, const nlohmann::json& extra) {
  if (h5_) h5_->finish();
  std::string csv = "id,x,y,z,vx,vy,vz,diameter,mass,temperature_mean_K,temperature_surface_K,temperature_center_K,shells\n";
  const auto& p = *s.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    csv += std::to_string(p.id[i]);
    const bool known = i < s.shells.size();
    for (double v : {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], 2 * p.radius[i], p.solid_mass(i),
                     known ? s.temperature_mean_K[i] : p.temperature[i], p.temperature[i],
                     known ? s.temperature_center_K[i] : p.temperature[i]})
      csv += "," + number(v);
    csv += "," + std::to_string(known ? s.shells[i] : 1) + "\n";
  }
  write_text_atomically(dir_ / "particles_final.csv", csv);
  nlohmann::json j = summary.to_json();
  if (extra.is_object()) j.update(extra);
  write_text_atomically(dir_ / "summary.json", j.dump(2) + "\n");
}

void RunWriter::write_failed_summary(const std::filesystem::path& out_dir, const std::string& reason) {
  nlohmann::json j = {{"status", "failed"}, {"reason", reason}};
  write_text_atomically(out_dir / "summary.json", j.dump(2) + "\n");
}

}  // namespace meltsim::postprocess
