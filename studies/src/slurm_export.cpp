#include <meltsim/studies/slurm_export.hpp>

#include <meltsim/postprocess/geometry_outputs.hpp>

#include <sstream>

namespace meltsim::studies {

namespace {
// Single quotes for the shell: paths with spaces survive.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

std::string index_ranges(const std::vector<std::size_t>& indices) {
  std::string out;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    out += (out.empty() ? "" : ",") + std::to_string(indices[i]);
    if (j > i) out += "-" + std::to_string(indices[j]);
    i = j + 1;
  }
  return out;
}

std::filesystem::path write_slurm_script(const Study& study, const std::vector<std::size_t>& indices,
                                         const SlurmOptions& o) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# meltsim study " << study.name << ": one array task per case (" << indices.size() << " of "
    << study.cases.size() << " still to run when this was written).\n"
    << "# Submit: sbatch " << (o.out / "study.sbatch").string() << "\n"
    << "# Then collect results.csv and the plots (finished cases are skipped):\n"
    << "#   " << o.executable.string() << " study " << study.file.string() << " --out " << o.out.string() << "\n"
    << "#SBATCH --job-name=" << study.name << "\n"
    << "#SBATCH --array=" << index_ranges(indices) << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << o.threads << "\n"
    << "#SBATCH --output=" << (o.out / "slurm-%A_%a.out").string() << "\n";
  for (const auto& extra : o.sbatch) s << "#SBATCH " << extra << "\n";
  s << "set -euo pipefail\n"
    << "exec " << quoted(o.executable.string()) << " study " << quoted(study.file.string()) << " --out "
    << quoted(o.out.string()) << " --case \"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-" << o.threads
    << "}\"\n";
  const auto file = o.out / "study.sbatch";
  postprocess::write_text_atomically(file, s.str());
  std::filesystem::permissions(file, std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec,
                               std::filesystem::perm_options::add);
  return file;
}

}  // namespace meltsim::studies
