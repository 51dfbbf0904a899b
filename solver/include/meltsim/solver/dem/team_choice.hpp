#pragma once
// How many threads step a bed of middling size (kTeamTrialMin to kParallelMin particles): timed,
// not assumed. Such a bed among mesh walls gains from a second thread (1.26x with 139 granules,
// bench/README.md, session 17), a small one in a box loses, and a team whose other core runs
// another process loses most: each of its step's barriers can wait out a time slice (two such
// tests side by side took 342 s instead of 58 s). So both team sizes are timed per particle step,
// the cheaper one steps on, and the other is timed once more when its last call would cost at
// most kProbeShare of the time stepped since it was last timed: a team stuck behind another
// process costs that share and no more, and a bed that changes is followed.
#include <cstddef>

namespace meltsim::solver::dem {

// The bed sizes between which the team size is timed: below, one thread; above, all of them.
constexpr std::size_t kTeamTrialMin = 64;

class TeamChoice {
 public:
  static constexpr double kProbeShare = 0.02;
  // The team for the next call: 1 or `most`.
  int choose(int most);
  // What the call on `team` threads cost: `seconds` of wall time for `particle_steps`.
  void record(int team, double seconds, double particle_steps);

 private:
  struct Timing {
    double per_step = 0;   // s per particle step
    double last_call = 0;  // s of its last call
    bool known = false;
  };
  int best() const { return t_[1].per_step < t_[0].per_step ? 1 : 0; }
  Timing t_[2];
  double since_probe_ = 0;  // s stepped by the better team since the other was last timed
  int most_ = 0;
};

}  // namespace meltsim::solver::dem
