#include <meltsim/studies/runner.hpp>

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>

namespace meltsim::studies {

namespace {
std::string describe(const CaseResult& r) {
  char text[200];
  if (r.status == "ok") {
    std::string rate = r.melting_rate_g_per_min ? "" : "no rate";
    if (r.melting_rate_g_per_min) std::snprintf(text, sizeof text, "%.3g g/min", *r.melting_rate_g_per_min), rate = text;
    std::snprintf(text, sizeof text, "ok, %s, %.3g s", rate.c_str(), r.wall_time_s.value_or(0));
    return text;
  }
  return r.status + (r.reason.empty() ? "" : ": " + r.reason);
}
}  // namespace

int threads_per_case(int threads, int jobs, unsigned cores) {
  if (threads > 0) return threads;
  return std::max(1, int(std::max(1u, cores)) / std::max(1, jobs));
}

Plan plan_study(const Study& study, const RunOptions& options) {
  Plan plan;
  plan.results.resize(study.cases.size());
  for (const auto& c : study.cases) {
    const bool wanted = options.only.empty() || std::count(options.only.begin(), options.only.end(), c.index);
    auto done = finished_result(study, c, options.out);
    if (done && !(options.rerun_failed && done->status != "ok")) {
      plan.results[c.index] = *done;
    } else if (wanted) {
      plan.to_run.push_back(c.index);
    }
  }
  return plan;
}

void Progress::line(const std::string& text) {
  std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
}

void Progress::started(const Case& c, int threads, const std::string& where) {
  std::lock_guard lock(mutex_);
  line("[" + std::to_string(done_) + "/" + std::to_string(total_) + "] " + c.name + ": started on " +
       std::to_string(threads) + (threads == 1 ? " thread" : " threads") + where);
}

void Progress::finished(const Case& c, const CaseResult& r, const std::string& where) {
  std::lock_guard lock(mutex_);
  ++done_;
  line("[" + std::to_string(done_) + "/" + std::to_string(total_) + "] " + c.name + ": " + describe(r) + where);
}

void Progress::skipped(const Case& c, const CaseResult& r) {
  std::lock_guard lock(mutex_);
  ++done_;
  line("[" + std::to_string(done_) + "/" + std::to_string(total_) + "] " + c.name + ": skipped (finished before: " +
       describe(r) + ")");
}

void run_local(const Study& study, const RunOptions& options, Plan& plan, Progress& progress) {
  // Fewer cases than jobs: the cores go to the cases there are.
  const int jobs = std::max(1, std::min<int>(options.jobs, int(plan.to_run.size())));
  const int threads = threads_per_case(options.threads, jobs, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  // Each worker thread keeps one child process running until the queue is empty.
  auto worker = [&] {
    for (std::size_t k; (k = next++) < plan.to_run.size();) {
      const Case& c = study.cases[plan.to_run[k]];
      try {
        progress.started(c, threads);
        const pid_t pid = start_case(study, c, options.out, threads, options.executable);
        plan.results[c.index] = finish_case(case_dir(options.out, c), *wait_case(pid));
        progress.finished(c, plan.results[c.index]);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = plan.to_run.size();  // start no more cases; those running finish
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace meltsim::studies
