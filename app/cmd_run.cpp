// meltsim run SCENE --out DIR: simulate a scene, write its outputs, print the key numbers.
#include "cli.hpp"

#include <meltsim/postprocess/checkpoint_file.hpp>
#include <meltsim/postprocess/display.hpp>
#include <meltsim/postprocess/output_error.hpp>
#include <meltsim/postprocess/render.hpp>
#include <meltsim/postprocess/run_writer.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/simulation.hpp>

#include <csignal>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

namespace meltsim::app {

namespace {

// SIGINT / SIGTERM: the run stops at the next chunk of steps, after a last checkpoint.
volatile std::sig_atomic_t stop_signal = 0;
extern "C" void on_stop_signal(int sig) { stop_signal = sig; }

// Progress on a terminal (one line, rewritten), plain log lines every 10 s otherwise.
class Console : public solver::RunObserver {
 public:
  Console(bool quiet, solver::RunObserver& writer) : quiet_(quiet), tty_(isatty(STDERR_FILENO)), writer_(writer) {}
  void row(const solver::TimeseriesRow& r) override { writer_.row(r); }
  void checkpoint(solver::StateArchive& state) override { writer_.checkpoint(state); }
  bool stop_requested() override { return stop_signal != 0; }
  void snapshot(const solver::Snapshot& s) override { writer_.snapshot(s); }
  void warning(const std::string& w) override {
    if (tty_ && line_) std::fputc('\n', stderr), line_ = false;
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  void progress(const std::string& phase, double t, double end, double rate) override {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (phase != phase_) phase_ = phase, phase_start_ = now;
    const double since = std::chrono::duration<double>(now - last_).count();
    if (since < (tty_ ? 0.5 : 10.0)) return;
    last_ = now;
    const double spent = std::chrono::duration<double>(now - phase_start_).count();
    const double eta = t > 0 ? spent * (end - t) / t : 0;
    std::fprintf(stderr, "%s%-8s t = %8.4f s of %g s  %5.1f %%  ETA %6.0f s  %.3g particle-steps/s%s", tty_ ? "\r" : "",
                 phase.c_str(), t, end, end > 0 ? 100 * t / end : 100.0, eta, rate, tty_ ? "   " : "\n");
    line_ = tty_;
  }
  void done() {
    if (line_) std::fputc('\n', stderr);
  }

 private:
  bool quiet_, tty_, line_ = false;
  solver::RunObserver& writer_;
  std::string phase_;
  std::chrono::steady_clock::time_point last_{}, phase_start_{};
};

// A result file could not be written (the writers removed their half-written file): the run stops.
// summary.json says why, if it can still be written, and how to go on from the last checkpoint.
// It ends with _Exit: HDF5 1.10 keeps a file whose close failed in its table and crashes on it in
// its exit handler (CVE-2020-10812, fixed in 1.14); our own files are all closed by then.
[[noreturn]] void stop_on_output_error(const std::string& out, const std::string& what, double t) {
  char at[64];
  std::snprintf(at, sizeof at, " (the run stopped at t = %.6g s)", t);
  std::string reason = what + at;
  if (!postprocess::list_checkpoints(out).empty())
    reason += "; make room, then go on from the last checkpoint: meltsim run --resume " + out;
  try {
    postprocess::RunWriter::write_failed_summary(out, reason);
  } catch (const std::exception&) {  // the disk is full: the message below is all there is
  }
  std::fprintf(stderr, "error: %s\n", reason.c_str());
  std::fflush(nullptr);
  std::_Exit(int(kFailed));
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Simulate a scene: timeseries.csv, summary.json, particles_final.csv, vtk/");
  auto opts = std::make_shared<SceneOptions>();
  opts->add_to(*cmd, false);
  auto out = std::make_shared<std::string>("run-out");
  auto threads = std::make_shared<int>(0);
  auto quiet = std::make_shared<bool>(false);
  auto resume = std::make_shared<std::string>();
  cmd->add_option("--out,-o", *out, "Output folder")->capture_default_str();
  cmd->add_option("--threads,-t", *threads, "OpenMP threads (default: numerics.threads, 0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet,-q", *quiet, "No progress output");
  cmd->add_option("--resume", *resume,
                  "Continue the run in this folder from its latest checkpoint (no SCENE: the folder's scene.resolved.json)")
      ->type_name("DIR");
  return {cmd, [opts, out, threads, quiet, resume] {
            const bool resuming = !resume->empty();
            if (resuming && (!opts->scene.empty() || !opts->overrides.empty()))
              throw UsageError("--resume DIR takes its scene from DIR/scene.resolved.json: give no SCENE or --set");
            if (!resuming && opts->scene.empty()) throw UsageError("scene: a scene file is required (or --resume DIR)");
            if (resuming) {
              *out = *resume;
              if (!std::filesystem::exists(*out + "/scene.resolved.json"))
                throw UsageError("--resume " + *out + ": no scene.resolved.json there (not a run folder)");
              std::ifstream summary(*out + "/summary.json");
              const auto done = nlohmann::json::parse(summary, nullptr, false);
              if (done.is_object() && done.value("status", "") == "ok")
                throw UsageError("--resume " + *out + ": the run has finished (summary.json: status ok); nothing to resume");
            }
            const auto scene = solver::load_scene(resuming ? *out + "/scene.resolved.json" : opts->scene, opts->overrides);
            int n = *threads ? *threads : scene.resolved["numerics"]["threads"].get<int>();
            if (n <= 0) n = int(std::max(1u, std::thread::hardware_concurrency()));
            solver::Simulation sim(scene, n);  // bad input fails here, before anything is written
            // The newest checkpoint that reads back whole (one being written when the process was
            // killed never got its final name, but a disk can still spoil one).
            std::optional<solver::StateArchive> state;
            std::vector<std::string> skipped;
            if (resuming) {
              for (const auto& file : postprocess::list_checkpoints(*out)) {
                try {
                  state = postprocess::read_checkpoint(file);
                  sim.checkpoint(*state);
                  break;
                } catch (const solver::SceneError&) {
                  throw;
                } catch (const std::exception& e) {
                  skipped.push_back(e.what());
                  state.reset();
                }
              }
              if (!state)
                throw UsageError("--resume " + *out + ": no readable checkpoint in " + *out + "/checkpoints" +
                                 (skipped.empty() ? std::string(" (set numerics.checkpoint_interval, or stop a run with Ctrl-C)")
                                                  : ": " + skipped.front()));
            } else {
              prepare_output_dir(*out);
            }
            solver::RunSummary summary;
            try {
              postprocess::RunWriter writer(*out, scene, sim.part_geometry(), state ? &*state : nullptr);
              Console console(*quiet, writer);
              for (const auto& w : skipped) console.warning("skipped a checkpoint: " + w);
              for (const auto& w : writer.resume_warnings()) console.warning(w);
              if (resuming && !*quiet)
                std::fprintf(stderr, "resuming %s at t = %.6g s\n", out->c_str(), state->number("meta/time_s"));
              std::signal(SIGINT, on_stop_signal);
              std::signal(SIGTERM, on_stop_signal);
              summary = sim.run(console);
              console.done();
              writer.finish(summary, sim.snapshot());
            } catch (const postprocess::OutputError& e) {
              stop_on_output_error(*out, e.what(), sim.snapshot().time_s);
            }
            if (summary.status == "interrupted") {
              std::fprintf(stderr, "interrupted: %s\n", summary.reason.c_str());
              return 128 + int(stop_signal);
            }
            if (summary.status != "ok") {
              std::fprintf(stderr, "error: %s\n", summary.reason.c_str());
              return int(kFailed);
            }
            if (!*quiet)
              std::printf("done: %.4g s simulated in %zu steps of %.3g s (%.0f %% of the Rayleigh time), %zu particles, "
                          "%.3g particle-steps/s on %d threads, wall time %.1f s\nresults in %s/\n",
                          summary.simulated_time_s, summary.steps, summary.dt_s, 100 * summary.rayleigh_fraction,
                          summary.particles_final, summary.particle_steps_per_s, summary.threads, summary.wall_time_s,
                          out->c_str());
            if (scene.resolved["output"].value("images", false)) {
              // The run's results are written: a rendering failure costs only the images.
              try {
                postprocess::VirtualDisplay display;
                const auto images = postprocess::render_run(*out, std::filesystem::path(*out) / "images", {});
                if (!*quiet) std::printf("images in %s/images/ (%zu)\n", out->c_str(), images.size());
              } catch (const std::exception& e) {
                std::fprintf(stderr, "warning: output.images: no images rendered: %s\n", e.what());
              }
            }
            return int(kOk);
          }};
}

}  // namespace meltsim::app
