#pragma once
// The agent's parameters as data: name, type, default, range, unit and description in one table
// (parameters.cc). The same table validates the YAML config at start and ParamSet over the link.

#include <map>
#include <string>
#include <vector>

#include "shared/protocol/messages.h"

namespace kestrel::agent::app {

struct ParamSpec {
  std::string name;                 // dotted: "link.lost_after_s" is link: {lost_after_s: ...}
  protocol::ParamType type = protocol::ParamType::kDouble;
  double default_value = 0;
  double min = 0;
  double max = 0;
  std::string unit;
  std::string description;
  bool settable_in_flight = true;   // false: read at start only; a ParamSet is refused
};

// Every parameter the agent knows, with its shipped default.
const std::vector<ParamSpec>& AgentParamSpecs();

// Current parameter values, always within their specs.
class ParamStore {
 public:
  explicit ParamStore(const std::vector<ParamSpec>& specs);

  // Sets name to value; returns an empty string, or why the value was refused (unknown name,
  // not an integer, outside [min, max], not settable while running).
  std::string Set(const std::string& name, double value, bool at_start = false);

  // Returns the value of a known parameter (a typo is a programming error: it aborts).
  double Get(const std::string& name) const;
  int GetInt(const std::string& name) const { return static_cast<int>(Get(name)); }

  // Loads a YAML config: every leaf must be a known parameter of the right type and range.
  // Returns an empty string or every problem found, one per line, each naming file, line and key.
  std::string LoadYaml(const std::string& path);

  // Returns the parameters (one when name is given) as the link describes them; empty when unknown.
  std::vector<protocol::ParamInfo> Describe(const std::string& name = "") const;

  const std::vector<ParamSpec>& specs() const { return specs_; }

 private:
  const ParamSpec* Find(const std::string& name) const;
  std::vector<ParamSpec> specs_;
  std::map<std::string, double> values_;
};

}  // namespace kestrel::agent::app
