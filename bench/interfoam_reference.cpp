#include "interfoam_reference.hpp"

#include "process.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace meltsim::bench {

namespace fs = std::filesystem;

namespace {

struct Mesh {
  int nx = 0, ny = 0;
  double h = 0, width = 0, height = 0;
};

Mesh mesh_of(const solver::fluid::DamBreakSettings& s) {
  Mesh m;
  m.h = s.cell;
  m.nx = int(std::lround(s.tank_width / s.cell));
  m.ny = int(std::lround(s.tank_height / s.cell));
  m.width = m.nx * m.h;  // as meltsim's Grid: whole cells
  m.height = m.ny * m.h;
  return m;
}

double time_scale(const solver::fluid::DamBreakSettings& s) { return std::sqrt(s.column_width / (2 * s.gravity)); }

std::string header(const char* cls, const char* object, const char* location = nullptr) {
  std::ostringstream s;
  s << "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class " << cls << ";\n";
  if (location) s << "    location \"" << location << "\";\n";
  s << "    object " << object << ";\n}\n\n";
  return s.str();
}

// One boundaryField entry per patch; the top's entry depends on closed_top.
std::string boundary_field(const InterFoamCase& c, const std::string& wall, const std::string& top_open) {
  const std::string top = c.closed_top ? wall : top_open;
  return "boundaryField\n{\n    leftWall { " + wall + " }\n    rightWall { " + wall + " }\n    lowerWall { " + wall +
         " }\n    top { " + top + " }\n    frontAndBack { type empty; }\n}\n";
}

void write_case(const InterFoamCase& c, const fs::path& dir) {
  const auto& s = c.dam;
  const Mesh m = mesh_of(s);
  fs::remove_all(dir);
  for (const char* sub : {"0", "constant", "system"}) fs::create_directories(dir / sub);

  std::ofstream(dir / "system/blockMeshDict")
      << header("dictionary", "blockMeshDict") << "convertToMeters 1;\n\nvertices\n(\n    (0 0 0) (" << num(m.width)
      << " 0 0) (" << num(m.width) << ' ' << num(m.height) << " 0) (0 " << num(m.height) << " 0)\n    (0 0 "
      << num(m.h) << ") (" << num(m.width) << " 0 " << num(m.h) << ") (" << num(m.width) << ' ' << num(m.height)
      << ' ' << num(m.h) << ") (0 " << num(m.height) << ' ' << num(m.h) << ")\n);\n\n"
      << "blocks\n(\n    hex (0 1 2 3 4 5 6 7) (" << m.nx << ' ' << m.ny << " 1) simpleGrading (1 1 1)\n);\n\n"
      << "boundary\n(\n"
      << "    leftWall { type wall; faces ((0 4 7 3)); }\n"
      << "    rightWall { type wall; faces ((2 6 5 1)); }\n"
      << "    lowerWall { type wall; faces ((1 5 4 0)); }\n"
      << "    top { type " << (c.closed_top ? "wall" : "patch") << "; faces ((3 7 6 2)); }\n"
      << "    frontAndBack { type empty; faces ((0 3 2 1) (4 5 6 7)); }\n);\n";

  // The initial column: meltsim's sub-sampled cell fractions, not setFields' whole cells (the
  // column's edges fall at 22.86 and 45.72 cells at 2.5 mm). blockMesh numbers cells x fastest.
  const auto alpha = solver::fluid::dam_break_initial_alpha(s);
  {
    std::ofstream f(dir / "0/alpha.water");
    f << header("volScalarField", "alpha.water", "0") << "dimensions [0 0 0 0 0 0 0];\n\n"
      << "internalField nonuniform List<scalar>\n" << alpha.size() << "\n(\n";
    for (double v : alpha) f << num(v) << '\n';
    f << ")\n;\n\n"
      << boundary_field(c, "type zeroGradient;", "type inletOutlet; inletValue uniform 0; value uniform 0;");
  }
  std::ofstream(dir / "0/U") << header("volVectorField", "U", "0")
                             << "dimensions [0 1 -1 0 0 0 0];\n\ninternalField uniform (0 0 0);\n\n"
                             << boundary_field(c, "type noSlip;",
                                               "type pressureInletOutletVelocity; value uniform (0 0 0);");
  std::ofstream(dir / "0/p_rgh") << header("volScalarField", "p_rgh", "0")
                                 << "dimensions [1 -1 -2 0 0 0 0];\n\ninternalField uniform 0;\n\n"
                                 << boundary_field(c, "type fixedFluxPressure; value uniform 0;",
                                                   "type totalPressure; p0 uniform 0;");

  const auto& fl = s.fluid;
  std::ofstream(dir / "constant/transportProperties")
      << header("dictionary", "transportProperties", "constant") << "phases (water air);\n\n"
      << "water\n{\n    transportModel Newtonian;\n    nu " << num(fl.melt_viscosity / fl.melt_density)
      << ";\n    rho " << num(fl.melt_density) << ";\n}\n\n"
      << "air\n{\n    transportModel Newtonian;\n    nu " << num(fl.air_viscosity / fl.air_density)
      << ";\n    rho " << num(fl.air_density) << ";\n}\n\nsigma " << num(fl.surface_tension) << ";\n";
  std::ofstream(dir / "constant/turbulenceProperties")
      << header("dictionary", "turbulenceProperties", "constant") << "simulationType laminar;\n";
  std::ofstream(dir / "constant/g") << header("uniformDimensionedVectorField", "g", "constant")
                                    << "dimensions [0 1 -2 0 0 0 0];\nvalue (0 " << num(-s.gravity) << " 0);\n";

  // Time control as the tutorial (Courant 1, adjustable steps); fields written only at the end,
  // the floor row (cell centres, cell values) every sample_tau (adjustableRunTime: interFoam lands
  // on those times, which shortens its steps) or, for sample_tau = 0, after every step.
  const double end = s.end_tau * time_scale(s), every = s.sample_tau * time_scale(s);
  std::ofstream(dir / "system/controlDict")
      << header("dictionary", "controlDict", "system")
      << "application interFoam;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\nendTime " << num(end)
      << ";\ndeltaT 1e-4;\nwriteControl adjustableRunTime;\nwriteInterval " << num(end)
      << ";\npurgeWrite 0;\nwriteFormat ascii;\nwritePrecision 10;\nwriteCompression off;\n"
      << "timeFormat general;\ntimePrecision 10;\nrunTimeModifiable no;\nadjustTimeStep yes;\n"
      << "maxCo " << num(c.max_courant) << ";\nmaxAlphaCo " << num(c.max_alpha_courant) << ";\nmaxDeltaT 1;\n\n"
      << "functions\n{\n    floor\n    {\n        type sets;\n        libs (sampling);\n"
      << (every > 0 ? "        executeControl adjustableRunTime;\n        executeInterval " + num(every) +
                          ";\n        writeControl adjustableRunTime;\n        writeInterval " + num(every) + ";\n"
                    : std::string("        executeControl timeStep;\n        writeControl timeStep;\n"))
      << "        interpolationScheme cell;\n        setFormat raw;\n        fields (alpha.water);\n"
      << "        sets\n        (\n            row\n            {\n                type midPoint;\n"
      << "                axis x;\n                start (0 " << num(0.5 * m.h) << ' ' << num(0.5 * m.h)
      << ");\n                end (" << num(m.width) << ' ' << num(0.5 * m.h) << ' ' << num(0.5 * m.h)
      << ");\n            }\n        );\n    }\n}\n";

  std::ofstream(dir / "system/fvSchemes")
      << header("dictionary", "fvSchemes", "system")
      << "ddtSchemes { default Euler; }\ngradSchemes { default Gauss linear; }\n"
      << "divSchemes\n{\n    div(rhoPhi,U) Gauss linearUpwind grad(U);\n    div(phi,alpha) Gauss vanLeer;\n"
      << "    div(phirb,alpha) Gauss linear;\n    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;\n}\n"
      << "laplacianSchemes { default Gauss linear corrected; }\ninterpolationSchemes { default linear; }\n"
      << "snGradSchemes { default corrected; }\n";
  // The tutorial's solvers; a closed tank needs a pressure reference (the top right cell, in air).
  std::ofstream(dir / "system/fvSolution")
      << header("dictionary", "fvSolution", "system") << "solvers\n{\n"
      << "    \"alpha.water.*\"\n    {\n        nAlphaCorr 2;\n        nAlphaSubCycles 1;\n        cAlpha "
      << num(c.c_alpha) << ";\n        MULESCorr yes;\n        nLimiterIter 5;\n"
      << "        solver smoothSolver;\n        smoother symGaussSeidel;\n        tolerance 1e-8;\n        relTol 0;\n    }\n"
      << "    \"pcorr.*\" { solver PCG; preconditioner DIC; tolerance 1e-5; relTol 0; }\n"
      << "    p_rgh { solver PCG; preconditioner DIC; tolerance 1e-07; relTol 0.05; }\n"
      << "    p_rghFinal { $p_rgh; relTol 0; }\n"
      << "    U { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-06; relTol 0; }\n}\n\n"
      << "PIMPLE\n{\n    momentumPredictor no;\n    nOuterCorrectors 1;\n    nCorrectors 3;\n"
      << "    nNonOrthogonalCorrectors 0;\n"
      << (c.closed_top ? "    pRefCell " + std::to_string(long(m.nx) * m.ny - 1) + ";\n    pRefValue 0;\n" : "")
      << "}\n\nrelaxationFactors { equations { \".*\" 1; } }\n";
}

// OpenFOAM's environment: this process's, or the one its bashrc sets up (sourced once here, so
// that the timed runs do not include it; Debian's bashrc is noisy: silenced).
struct FoamEnvironment {
  bool own = true;
  std::vector<std::string> vars;  // "NAME=value", when !own
};

std::optional<FoamEnvironment> load_environment(const fs::path& bashrc, const fs::path& dir) {
  FoamEnvironment e;
  if (bashrc.empty()) return e;
  const fs::path out = dir / "environment";
  if (run_process({"/bin/bash", "-c", "source \"$0\" >/dev/null 2>&1; env -0", bashrc.string()}, dir, out) != 0)
    return std::nullopt;
  const std::string text = read_text(out);
  for (std::size_t at = 0; at < text.size();) {
    const auto end = std::min(text.find('\0', at), text.size());
    if (end > at) e.vars.push_back(text.substr(at, end - at));
    at = end + 1;
  }
  e.own = false;
  return e;
}

// Runs an OpenFOAM application in dir, log into dir/log.<app>; -1 when it is not on the PATH.
int run_app(const FoamEnvironment& env, const std::string& app, const fs::path& dir) {
  std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  if (!env.own)
    for (const auto& v : env.vars)
      if (v.rfind("PATH=", 0) == 0) path = v.substr(5);
  std::istringstream dirs(path);
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path exe = fs::path(d.empty() ? "." : d) / app;
    std::error_code ec;
    if (fs::is_regular_file(exe, ec))
      return run_process({exe.string()}, dir, dir / ("log." + app), env.own ? nullptr : &env.vars);
  }
  return -1;
}

// Numbers in a file of the `raw` set format ("x value" per line, '#' comments).
std::vector<std::pair<double, double>> read_xy(const fs::path& file) {
  std::vector<std::pair<double, double>> out;
  std::ifstream f(file);
  for (std::string line; std::getline(f, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    double x, v;
    if (in >> x >> v) out.emplace_back(x, v);
  }
  return out;
}

// The floor row from sampled (x, alpha) at cell centres; false when a cell is missing.
bool floor_row(const std::vector<std::pair<double, double>>& xy, const Mesh& m, std::vector<double>& row) {
  row.assign(m.nx, -1);
  for (const auto& [x, v] : xy) {
    const int i = int(std::floor(x / m.h));
    if (i >= 0 && i < m.nx) row[i] = v;
  }
  return std::none_of(row.begin(), row.end(), [](double v) { return v < 0; });
}

// internalField of an ASCII volScalarField (uniform or nonuniform List<scalar>).
bool read_internal_field(const fs::path& file, std::vector<double>& values, std::size_t cells) {
  const std::string text = read_text(file);
  const auto at = text.find("internalField");
  if (at == std::string::npos) return false;
  std::istringstream in(text.substr(at + 13));
  std::string kind;
  in >> kind;
  if (kind == "uniform") {
    double v;
    in >> v;
    values.assign(cells, v);
    return bool(in);
  }
  std::string type;
  std::size_t n = 0;
  char open = 0;
  in >> type >> n >> open;
  if (kind != "nonuniform" || n != cells || open != '(') return false;
  values.resize(n);
  for (double& v : values) in >> v;
  return bool(in);
}

}  // namespace

std::optional<fs::path> openfoam_environment() {
  if (std::getenv("WM_PROJECT_DIR") && find_on_path({"interFoam"})) return fs::path();
  std::vector<fs::path> candidates{"/usr/share/openfoam/etc/bashrc"};  // Debian, Ubuntu
  for (const char* root : {"/usr/lib/openfoam", "/opt"}) {             // openfoam.com packages, tarballs
    std::error_code ec;
    for (const auto& d : fs::directory_iterator(root, ec)) {
      std::string name = d.path().filename().string();
      std::transform(name.begin(), name.end(), name.begin(), [](unsigned char ch) { return std::tolower(ch); });
      if (name.find("openfoam") != std::string::npos) candidates.push_back(d.path() / "etc/bashrc");
    }
  }
  for (const auto& c : candidates)
    if (fs::is_regular_file(c)) return c;
  return std::nullopt;
}

InterFoamResult run_interfoam(const InterFoamCase& c, const fs::path& dir) {
  InterFoamResult r;
  auto fail = [&r](std::string why) {
    r.error = std::move(why);
    return r;
  };
  const auto env = openfoam_environment();
  if (!env) return fail("OpenFOAM not found (apt-get install openfoam, or scripts/setup --bench)");
  const Mesh m = mesh_of(c.dam);
  r.cells = long(m.nx) * m.ny;
  try {
    write_case(c, dir);
  } catch (const std::exception& e) {
    return fail(std::string("writing the case: ") + e.what());
  }
  const auto environment = load_environment(*env, dir);
  if (!environment) return fail("sourcing " + env->string() + " failed");
  if (run_app(*environment, "blockMesh", dir) != 0)
    return fail("blockMesh failed or not found, see " + (dir / "log.blockMesh").string());
  auto child_cpu = [] {  // user + system time of the waited-for children
    rusage u{};
    ::getrusage(RUSAGE_CHILDREN, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  };
  const double cpu0 = child_cpu();
  const auto t0 = std::chrono::steady_clock::now();
  const int code = run_app(*environment, "interFoam", dir);
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_seconds = child_cpu() - cpu0;
  const std::string log = read_text(dir / "log.interFoam");
  if (code != 0 || log.find("\nEnd") == std::string::npos)
    return fail("interFoam failed (exit " + std::to_string(code) + "), see " + (dir / "log.interFoam").string());

  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("Time = ", 0) == 0) ++r.steps;
    if (line.rfind("ExecutionTime = ", 0) == 0) {
      const auto at = line.find("ClockTime = ");
      if (at != std::string::npos) r.clock_seconds = std::atof(line.c_str() + at + 12);
    }
  }

  // The sampled rows, one directory per time; tau = 0 from the initial field (not sampled).
  const double ts = time_scale(c.dam);
  std::map<double, fs::path> samples;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(dir / "postProcessing/floor", ec))
    for (const auto& f : fs::directory_iterator(d.path(), ec)) samples[std::atof(d.path().filename().c_str())] = f.path();
  const auto alpha0 = solver::fluid::dam_break_initial_alpha(c.dam);
  samples.erase(0.0);
  auto add = [&](double t, const std::vector<double>& row) {
    solver::fluid::FrontSample s;
    s.t = t;
    s.tau = t / ts;
    s.front = solver::fluid::row_front(row, m.h);
    s.z = s.front / c.dam.column_width;
    r.front.push_back(s);
  };
  add(0, std::vector<double>(alpha0.begin(), alpha0.begin() + m.nx));
  std::vector<double> row;
  for (const auto& [t, file] : samples) {
    if (!floor_row(read_xy(file), m, row)) return fail("floor sample without every cell: " + file.string());
    add(t, row);
  }
  if (r.front.size() < 2) return fail("no floor samples in " + (dir / "postProcessing/floor").string());

  // The last written time's full field, parsed: its floor row must give the last sample's front.
  double last = 0;
  fs::path last_dir;
  for (const auto& d : fs::directory_iterator(dir, ec)) {
    const std::string name = d.path().filename().string();
    char* end = nullptr;
    const double t = std::strtod(name.c_str(), &end);
    if (!name.empty() && *end == 0 && t > last) last = t, last_dir = d.path();
  }
  std::vector<double> field;
  if (last == 0 || !read_internal_field(last_dir / "alpha.water", field, std::size_t(r.cells)))
    return fail("cannot read alpha.water of the last time in " + dir.string());
  r.final_field_front = solver::fluid::row_front(std::span(field).first(m.nx), m.h);
  r.ok = true;
  return r;
}

}  // namespace meltsim::bench
