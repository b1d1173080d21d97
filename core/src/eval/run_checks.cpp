// Gait events and the plausibility check around `kinfuse run` (run_checks.hpp).
#include "kinfuse_core/eval/run_checks.hpp"

namespace kinfuse::core::eval {

RunChecks::RunChecks(const Chain& chain, SensorDriver& driver, OutputSink& outputs)
    : detector_(events::feet_of(chain.topology(), driver.layout()),
                events::thresholds_of(chain.topology())),
      tap_(driver, [this](const Frame& f) { detector_.add(f); }),
      plausibility_(chain) {
  sinks_.add(outputs);
  sinks_.add(plausibility_);
}

std::vector<std::string> RunChecks::finish(const std::string& prefix, std::ostream& warn) {
  if (!detector_.feet().empty())
    events::write_events_csv(prefix + "_events.csv", detector_.feet(), detector_.events());
  std::vector<std::string> w = plausibility_.warnings();
  for (const auto& line : w) warn << "warning: " << line << "\n";
  return w;
}

}  // namespace kinfuse::core::eval
