// The MPI task farm. The only file that includes mpi.h (MELTSIM_WITH_MPI: MPI found at configure time).
#include <meltsim/studies/mpi_farm.hpp>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <exception>
#include <stdexcept>
#include <thread>

#ifdef MELTSIM_WITH_MPI
#include <mpi.h>
#endif

namespace meltsim::studies {

bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

bool built_with_mpi() {
#ifdef MELTSIM_WITH_MPI
  return true;
#else
  return false;
#endif
}

int local_ranks() {
  const char* n = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  return n ? std::max(1, std::atoi(n)) : 1;
}

#ifndef MELTSIM_WITH_MPI

MpiSession::MpiSession() {
  throw std::runtime_error("started by mpirun, but this meltsim was built without MPI (install libopenmpi-dev and "
                           "reconfigure); run meltsim study without mpirun");
}
MpiSession::~MpiSession() = default;
int MpiSession::max(int value) const { return value; }
void run_farm(const Study&, const RunOptions&, Plan&, Progress&, const MpiSession&, int) {
  throw std::runtime_error("this meltsim was built without MPI");
}

#else

namespace {
// Worker -> rank 0: "ready", with the result of the case it just ran (JSON; "{}" the first time).
// Rank 0 -> worker: the next case index, or -1: no more work.
constexpr int kReady = 1, kWork = 2;

nlohmann::json to_json(std::size_t index, const CaseResult& r) {
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  return {{"index", index}, {"status", r.status}, {"reason", r.reason}, {"rate", opt(r.melting_rate_g_per_min)},
          {"onset", opt(r.melting_onset_s)}, {"molten", opt(r.molten_mass_percent)}, {"wall", opt(r.wall_time_s)},
          {"melted", opt(r.melted_rate_g_per_min)}, {"lost", opt(r.lost_rate_g_per_min)}};
}

CaseResult from_json(const nlohmann::json& j) {
  auto opt = [&](const char* k) { return j[k].is_number() ? std::optional<double>(j[k].get<double>()) : std::nullopt; };
  CaseResult r;
  r.status = j["status"], r.reason = j["reason"];
  r.melting_rate_g_per_min = opt("rate"), r.melting_onset_s = opt("onset"), r.molten_mass_percent = opt("molten"),
  r.wall_time_s = opt("wall"), r.melted_rate_g_per_min = opt("melted"), r.lost_rate_g_per_min = opt("lost");
  return r;
}

void send_ready(const std::string& text) { MPI_Send(text.data(), int(text.size()), MPI_CHAR, 0, kReady, MPI_COMM_WORLD); }

std::string where(int rank) { return " (rank " + std::to_string(rank) + ")"; }

// A worker: ask, run, report, until rank 0 says there is nothing left.
void work(const Study& study, const RunOptions& options, int threads) {
  std::string report = "{}";
  for (;;) {
    send_ready(report);
    long index = -1;
    MPI_Recv(&index, 1, MPI_LONG, 0, kWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (index < 0) return;
    const Case& c = study.cases[std::size_t(index)];
    const pid_t pid = start_case(study, c, options.out, threads, options.executable);
    report = to_json(c.index, finish_case(case_dir(options.out, c), *wait_case(pid))).dump();
  }
}

// Rank 0: answers requests and runs cases of its own in between (waitpid without blocking), so
// that with N ranks N cases run at a time.
void lead(const Study& study, const RunOptions& options, Plan& plan, Progress& progress, int ranks, int threads) {
  std::deque<std::size_t> queue(plan.to_run.begin(), plan.to_run.end());
  int workers_left = ranks - 1;
  pid_t own = -1;
  std::size_t own_case = 0;
  while (workers_left > 0 || own > 0 || !queue.empty()) {
    bool busy = false;
    if (own < 0 && !queue.empty()) {
      own_case = queue.front();
      queue.pop_front();
      progress.started(study.cases[own_case], threads, where(0));
      own = start_case(study, study.cases[own_case], options.out, threads, options.executable);
      busy = true;
    }
    if (own > 0) {
      if (const auto status = wait_case(own, false)) {
        const Case& c = study.cases[own_case];
        plan.results[own_case] = finish_case(case_dir(options.out, c), *status);
        progress.finished(c, plan.results[own_case], where(0));
        own = -1, busy = true;
      }
    }
    int waiting = 0;
    MPI_Status probe;
    MPI_Iprobe(MPI_ANY_SOURCE, kReady, MPI_COMM_WORLD, &waiting, &probe);
    if (waiting) {
      int length = 0;
      MPI_Get_count(&probe, MPI_CHAR, &length);
      std::string text(std::size_t(length), '\0');
      MPI_Recv(text.data(), length, MPI_CHAR, probe.MPI_SOURCE, kReady, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      const auto j = nlohmann::json::parse(text);
      if (j.contains("index")) {
        const std::size_t i = j["index"];
        plan.results[i] = from_json(j);
        progress.finished(study.cases[i], plan.results[i], where(probe.MPI_SOURCE));
      }
      long index = -1;
      if (!queue.empty()) {
        index = long(queue.front());
        queue.pop_front();
        progress.started(study.cases[std::size_t(index)], threads, where(probe.MPI_SOURCE));
      } else {
        --workers_left;
      }
      MPI_Send(&index, 1, MPI_LONG, probe.MPI_SOURCE, kWork, MPI_COMM_WORLD);
      busy = true;
    }
    if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}
}  // namespace

MpiSession::MpiSession() {
  MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  // Left by an exception on one rank: the others may wait for it, so end them all (their signal
  // handlers stop their cases; this rank stops its own).
  if (std::uncaught_exceptions() > 0 && size_ > 1) stop_running_cases(), MPI_Abort(MPI_COMM_WORLD, 1);
  MPI_Finalize();
}

int MpiSession::max(int value) const {
  int all = 0;
  MPI_Allreduce(&value, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return all;
}

void run_farm(const Study& study, const RunOptions& options, Plan& plan, Progress& progress, const MpiSession& mpi,
              int threads) {
  if (mpi.rank() == 0) lead(study, options, plan, progress, mpi.size(), threads);
  else work(study, options, threads);
  MPI_Barrier(MPI_COMM_WORLD);
}

#endif

}  // namespace meltsim::studies
