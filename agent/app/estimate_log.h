#pragma once
// The localization's estimate over a run, written beside the run report (FILE.estimate.csv) at
// the truth log's times, so that its error can be plotted against the twin's truth
// (FILE.truth.csv) and not only summed up in the report.

#include <string>

#include "agent/sim/csv_log.h"
#include "agent/slam/localization.h"

namespace kestrel::agent::app {

class EstimateLog {
 public:
  // Opens path for writing (replacing it) and writes the header; ok() tells whether it worked.
  explicit EstimateLog(const std::string& path);

  // Appends one row: the estimate and the size of the altitude's levels map.
  void Write(const slam::PoseEstimate& estimate, size_t levels);

  bool ok() const { return log_.ok(); }
  const std::string& error() const { return log_.error(); }
  uint64_t rows() const { return log_.rows(); }

 private:
  sim::CsvLog log_;
};

}  // namespace kestrel::agent::app
