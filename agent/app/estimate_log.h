#pragma once
// The localization's estimate over a run, written beside the run report (FILE.estimate.csv) at
// the truth log's times, so that its error can be plotted against the twin's truth
// (FILE.truth.csv) and not only summed up in the report.

#include <fstream>
#include <string>

#include "agent/slam/localization.h"

namespace kestrel::agent::app {

class EstimateLog {
 public:
  // Opens path for writing (replacing it) and writes the header; ok() tells whether it worked.
  explicit EstimateLog(const std::string& path);

  // Appends one row: the estimate and the size of the altitude's levels map.
  void Write(const slam::PoseEstimate& estimate, size_t levels);

  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  uint64_t rows() const { return rows_; }

 private:
  std::string path_;
  std::ofstream out_;
  bool ok_ = false;
  std::string error_;
  uint64_t rows_ = 0;
};

}  // namespace kestrel::agent::app
