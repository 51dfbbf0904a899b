#include <meltsim/solver/dem/team_choice.hpp>

namespace meltsim::solver::dem {

int TeamChoice::choose(int most) {
  if (most <= 1) return 1;
  if (most != most_) *this = TeamChoice{}, most_ = most;  // another machine share: time both anew
  if (!t_[0].known) return 1;
  if (!t_[1].known) return most;
  const int other = 1 - best();
  if (since_probe_ * kProbeShare >= t_[other].last_call) return other ? most : 1;
  return best() ? most : 1;
}

void TeamChoice::record(int team, double seconds, double particle_steps) {
  if (!(particle_steps > 0) || !(seconds >= 0)) return;
  const int k = team > 1 ? 1 : 0;
  Timing& t = t_[k];
  const double cost = seconds / particle_steps;
  if (!t_[0].known || !t_[1].known || k != best()) {
    // A first timing, or the other team timed again: its new figure replaces the stale one.
    t.per_step = cost;
    since_probe_ = 0;
  } else {
    // The team that steps: a running mean over the last few calls, so one slow call (the
    // scheduler) does not flip the choice.
    t.per_step += 0.25 * (cost - t.per_step);
    since_probe_ += seconds;
  }
  t.last_call = seconds;
  t.known = true;
}

}  // namespace meltsim::solver::dem
