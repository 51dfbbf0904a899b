// meltsim study STUDY --out DIR: a design study's cases (locally, under mpirun, or as a Slurm
// array), results.csv and the rate plots. The work is in studies/; this wires the options.
#include "cli.hpp"

#include <meltsim/postprocess/display.hpp>
#include <meltsim/postprocess/geometry_outputs.hpp>
#include <meltsim/studies/mpi_farm.hpp>
#include <meltsim/studies/plots.hpp>
#include <meltsim/studies/results.hpp>
#include <meltsim/studies/runner.hpp>
#include <meltsim/studies/slurm_export.hpp>
#include <meltsim/studies/study.hpp>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <thread>

namespace meltsim::app {

namespace {

struct StudyOptions {
  std::string study, out, export_to;
  int jobs = int(std::max(1u, std::thread::hardware_concurrency()));
  int threads = 0;
  bool list = false, collect = false, rerun_failed = false, no_plots = false;
  std::optional<std::size_t> only_case;
  std::vector<std::string> sbatch;
};

studies::Study load(const StudyOptions& o) {
  try {
    auto study = studies::load_study(o.study);
    studies::validate_cases(study);  // bad input ends here, before any case runs
    return study;
  } catch (const studies::StudyError& e) {
    throw UsageError(e.what());
  }
}

void list_cases(const studies::Study& study, const studies::RunOptions& run) {
  const auto plan = studies::plan_study(study, run);
  std::printf("%s: %zu cases (base scene %s)\n", study.name.c_str(), study.cases.size(), study.base_scene.c_str());
  for (const auto& c : study.cases) {
    const auto& r = plan.results[c.index];
    std::string sets;
    for (std::size_t k = 0; k < c.values.size(); ++k) sets += " " + study.parameters[k].key + "=" + c.values[k].dump();
    std::printf("%4zu  %-40s %-8s%s\n", c.index, c.name.c_str(), r.skipped ? r.status.c_str() : "to run", sets.c_str());
  }
}

// results.csv and the plots; returns how many cases are not ok.
std::size_t collect(const studies::Study& study, const StudyOptions& o, const studies::Plan& plan) {
  const auto table = studies::results_table(study, plan.results);
  const auto csv = std::filesystem::path(o.out) / "results.csv";
  studies::write_results(table, csv);
  std::size_t ok = 0, skipped = 0;
  for (const auto& r : plan.results) ok += r.status == "ok", skipped += r.skipped;
  if (!o.no_plots && ok > 0) {
    // The results are written: a rendering failure costs only the plots.
    try {
      postprocess::VirtualDisplay display;
      std::vector<std::string> labels;
      for (const auto& p : study.parameters) labels.push_back(p.label);
      studies::write_rate_plots(table, labels, std::filesystem::path(o.out) / "plots");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: no plots rendered: %s\n", e.what());
    }
  }
  std::printf("%s: %zu cases, %zu ok, %zu not ok, %zu skipped (finished before)\nresults in %s\n", study.name.c_str(),
              study.cases.size(), ok, study.cases.size() - ok, skipped, csv.c_str());
  return study.cases.size() - ok;
}

// --export slurm: the job script for the cases still to run.
int export_slurm(const studies::Study& study, const StudyOptions& o, const studies::Plan& plan) {
  if (plan.to_run.empty()) {
    std::printf("%s: all %zu cases are finished; nothing to export (meltsim study %s --out %s collects them)\n",
                study.name.c_str(), study.cases.size(), o.study.c_str(), o.out.c_str());
    return int(kOk);
  }
  studies::SlurmOptions slurm;
  slurm.out = std::filesystem::absolute(o.out).lexically_normal();
  slurm.executable = std::filesystem::read_symlink("/proc/self/exe");
  slurm.threads = o.threads > 0 ? o.threads : 1;
  slurm.sbatch = o.sbatch;
  const auto script = studies::write_slurm_script(study, plan.to_run, slurm);
  std::printf("%s: %zu of %zu cases in the job array %s\nsubmit:  sbatch %s\nthen:    meltsim study %s --out %s  "
              "(collects results.csv and the plots)\n",
              study.name.c_str(), plan.to_run.size(), study.cases.size(), studies::index_ranges(plan.to_run).c_str(),
              script.c_str(), o.study.c_str(), o.out.c_str());
  return int(kOk);
}

studies::RunOptions run_options(const StudyOptions& o, const studies::Study& study) {
  studies::RunOptions run;
  run.out = o.out;
  run.jobs = o.jobs;
  run.threads = o.threads;
  run.rerun_failed = o.rerun_failed;
  if (o.only_case) {
    if (*o.only_case >= study.cases.size())
      throw UsageError("--case " + std::to_string(*o.only_case) + ": the study has " + std::to_string(study.cases.size()) +
                       " cases (0-" + std::to_string(study.cases.size() - 1) + ")");
    run.only = {*o.only_case};
    run.jobs = 1;
  }
  return run;
}

void write_study_record(const studies::Study& study, const StudyOptions& o) {
  prepare_output_dir(o.out);
  postprocess::write_text_atomically(std::filesystem::path(o.out) / "study.resolved.json", studies::study_record(study).dump(2) + "\n");
}

// One machine: --list, --export, --case or the whole study, --jobs cases at a time.
int run_here(const StudyOptions& o) {
  const auto study = load(o);
  const auto run = run_options(o, study);
  if (o.list) {
    list_cases(study, run);
    return int(kOk);
  }
  write_study_record(study, o);
  auto plan = studies::plan_study(study, run);
  if (!o.export_to.empty()) return export_slurm(study, o, plan);
  if (o.only_case) {  // one array task: run it (unless finished), no results.csv
    studies::Progress progress(1);
    const auto& c = study.cases[*o.only_case];
    if (plan.to_run.empty()) progress.skipped(c, plan.results[c.index]);
    else studies::run_local(study, run, plan, progress);
    return plan.results[c.index].status == "ok" ? int(kOk) : int(kFailed);
  }
  studies::Progress progress(study.cases.size());
  for (const auto& c : study.cases)
    if (plan.results[c.index].skipped) progress.skipped(c, plan.results[c.index]);
  if (!o.collect) studies::run_local(study, run, plan, progress);
  return collect(study, o, plan) == 0 ? int(kOk) : int(kFailed);
}

// Under mpirun: every rank reads the study, rank 0 writes the folder and leads the farm.
int run_farm(const StudyOptions& o) {
  studies::MpiSession mpi;
  const bool lead = mpi.rank() == 0;
  std::optional<studies::Study> study;
  std::optional<studies::Plan> plan;
  studies::RunOptions run;
  // Set-up errors on any rank end every rank with one exit code, before any case runs.
  int code = int(kOk);
  std::string error;
  try {
    study = load(o);
    run = run_options(o, *study);
    if (lead) write_study_record(*study, o);
    plan = studies::plan_study(*study, run);
  } catch (const UsageError& e) {
    code = int(kBadInput), error = e.what();
  } catch (const std::exception& e) {
    code = int(kFailed), error = e.what();
  }
  const int lead_code = mpi.max(lead ? code : 0), all = mpi.max(code);
  // Every rank reads the same files: rank 0 speaks for all, the others only for what it did not see.
  if (code != int(kOk) && (lead || lead_code == int(kOk)))
    std::fprintf(stderr, "error: %s%s\n", lead ? "" : ("rank " + std::to_string(mpi.rank()) + ": ").c_str(), error.c_str());
  if (all != int(kOk)) return all;
  studies::Progress progress(study->cases.size());
  if (lead)
    for (const auto& c : study->cases)
      if (plan->results[c.index].skipped) progress.skipped(c, plan->results[c.index]);
  const int threads = studies::threads_per_case(o.threads, studies::local_ranks(), std::thread::hardware_concurrency());
  try {
    studies::run_farm(*study, run, *plan, progress, mpi, threads);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: rank %d: %s\n", mpi.rank(), e.what());  // leaving: MpiSession ends the other ranks
    throw;
  }
  return lead ? (collect(*study, o, *plan) == 0 ? int(kOk) : int(kFailed)) : int(kOk);
}

int run_study(const StudyOptions& o) {
  // The farm only for running the whole study: --list, --collect, --export and --case (a Slurm
  // array task) stay local.
  const bool farm = studies::launched_by_mpirun() && !o.list && !o.collect && !o.only_case && o.export_to.empty();
  studies::stop_cases_on_signals();  // a stopped study (Ctrl-C, kill, scancel, an MPI abort) stops its cases
  return farm ? run_farm(o) : run_here(o);
}

}  // namespace

Command add_study_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("study", "Run a design study: every case of STUDY.json, results.csv, rate plots");
  auto o = std::make_shared<StudyOptions>();
  cmd->add_option("study", o->study, "Study file (JSON: a base scene and the keys to vary, see studies/README.md)")->required();
  cmd->add_option("--out,-o", o->out, "Study folder (one folder per case, results.csv, plots/)")->required();
  cmd->add_option("--jobs,-j", o->jobs, "Cases at a time")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--threads,-t", o->threads, "Threads per case (default: max(1, cores / jobs))")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--list", o->list, "Print the cases and whether they are finished; run nothing");
  cmd->add_flag("--collect", o->collect,
                "Only collect results.csv and the plots from the finished cases (e.g. while a Slurm array runs); run nothing");
  cmd->add_option("--case", o->only_case, "Run only this case (its index in --list; for job arrays); no results.csv");
  cmd->add_option("--export", o->export_to, "Write a job script instead of running: slurm (DIR/study.sbatch)")
      ->check(CLI::IsMember({"slurm"}));
  cmd->add_option("--sbatch", o->sbatch, "An extra #SBATCH option for --export slurm, e.g. --sbatch=--time=02:00:00 (repeatable)")
      ->type_name("OPTION")->allow_extra_args(false);
  cmd->add_flag("--rerun-failed", o->rerun_failed, "Also rerun cases whose run failed (they are skipped otherwise)");
  cmd->add_flag("--no-plots", o->no_plots, "No plots (no X server needed)");
  return {cmd, [o] { return run_study(*o); }};
}

}  // namespace meltsim::app
