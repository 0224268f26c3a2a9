#pragma once
// The path flown since takeoff, as breadcrumbs, for the return-to-takeoff failsafe: the way back
// goes where the vehicle has already been, so through space known to be free. A crumb is dropped
// every spacing_m; coming back within spacing_m of an older crumb cuts the loop in between, so the
// way back is never longer than the way out and the memory stays bounded by the space visited.

#include <Eigen/Core>
#include <vector>

namespace kestrel::agent::control {

struct FlownPathOptions {
  double spacing_m = 0.5;
  size_t max_crumbs = 20000;  // 10 km at 0.5 m; beyond it the oldest loop-free part is thinned
};

class FlownPath {
 public:
  explicit FlownPath(const FlownPathOptions& options = FlownPathOptions()) : options_(options) {}

  // Starts a new path at position_m (a takeoff).
  void Start(const Eigen::Vector3d& position_m);
  // Adds position_m when it is spacing_m from the last crumb; cuts the loop when it is back near an
  // older crumb. Non-finite positions are ignored.
  void Add(const Eigen::Vector3d& position_m);
  // The crumbs from the start to the latest.
  const std::vector<Eigen::Vector3d>& crumbs() const { return crumbs_; }
  bool empty() const { return crumbs_.empty(); }
  // Length of the path through the crumbs, m.
  double length_m() const;

 private:
  const FlownPathOptions options_;
  std::vector<Eigen::Vector3d> crumbs_;
};

}  // namespace kestrel::agent::control
