#include "agent/control/flown_path.h"

namespace kestrel::agent::control {

void FlownPath::Start(const Eigen::Vector3d& position_m) {
  crumbs_.clear();
  if (position_m.allFinite()) crumbs_.push_back(position_m);
}

void FlownPath::Add(const Eigen::Vector3d& position_m) {
  if (!position_m.allFinite()) return;
  if (crumbs_.empty()) {
    crumbs_.push_back(position_m);
    return;
  }
  if ((position_m - crumbs_.back()).norm() < options_.spacing_m) return;
  // Back near an older crumb (not the last two, which are always near): drop the loop.
  for (size_t i = 0; i + 2 < crumbs_.size(); ++i) {
    if ((position_m - crumbs_[i]).norm() < options_.spacing_m) {
      crumbs_.resize(i + 1);
      return;
    }
  }
  crumbs_.push_back(position_m);
  if (crumbs_.size() > options_.max_crumbs) {
    // Keep the start and every other crumb after it: coarser, still along the flown path.
    std::vector<Eigen::Vector3d> thinned;
    thinned.reserve(crumbs_.size() / 2 + 2);
    for (size_t i = 0; i < crumbs_.size(); i += 2) thinned.push_back(crumbs_[i]);
    if (!(thinned.back() == crumbs_.back())) thinned.push_back(crumbs_.back());
    crumbs_.swap(thinned);
  }
}

double FlownPath::length_m() const {
  double sum = 0;
  for (size_t i = 1; i < crumbs_.size(); ++i) sum += (crumbs_[i] - crumbs_[i - 1]).norm();
  return sum;
}

}  // namespace kestrel::agent::control
