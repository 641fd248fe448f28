#include "agsp_learner/policy_selection.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "agsp_msgs/binary_io.h"

namespace agsp::learner {

PolicySelection::PolicySelection(int episodes, long late_from) : episodes_(episodes), late_from_(late_from) {
  if (episodes < 1) throw std::invalid_argument("PolicySelection: episodes per round must be >= 1");
}

PolicySelection::Outcome PolicySelection::endEpisode(double episode_return, long env_steps) {
  ++episodes_in_round_;
  round_min_ = std::min(round_min_, episode_return);
  Outcome o = Outcome::kContinue;
  if (round_min_ < bar_) {
    o = Outcome::kRejected;
  } else if (episodes_in_round_ >= round_episodes_) {
    bar_ = round_min_;
    o = Outcome::kSelected;
  }
  if (o == Outcome::kContinue) return o;
  episodes_in_round_ = 0;
  round_min_ = std::numeric_limits<double>::infinity();
  if (round_episodes_ == 1 && episodes_ > 1 && env_steps >= late_from_) {
    round_episodes_ = episodes_;
    if (std::isfinite(bar_)) bar_ -= 0.1 * std::fabs(bar_);
  }
  return o;
}

void PolicySelection::save(std::ostream& out) const {
  binary::put(out, static_cast<std::int32_t>(round_episodes_));
  binary::put(out, static_cast<std::int32_t>(episodes_in_round_));
  binary::put(out, round_min_);
  binary::put(out, bar_);
}

void PolicySelection::load(std::istream& in) {
  std::int32_t re = 0, ei = 0;
  double round_min = 0, bar = 0;
  binary::get(in, re);
  binary::get(in, ei);
  binary::get(in, round_min);
  binary::get(in, bar);
  if (!in) throw std::runtime_error("policy selection state is truncated");
  if ((re != 1 && re != episodes_) || ei < 0 || ei >= re || std::isnan(round_min) || std::isnan(bar))
    throw std::runtime_error("policy selection state is implausible (corrupt checkpoint)");
  round_episodes_ = re;
  episodes_in_round_ = ei;
  round_min_ = round_min;
  bar_ = bar;
}

}  // namespace agsp::learner
