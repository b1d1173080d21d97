// Gait events and the plausibility check around `kinfuse run` (run_checks.hpp).
#include "kinfuse_core/eval/run_checks.hpp"

#include "kinfuse_core/events_csv.hpp"

namespace kinfuse::core::eval {

RunChecks::RunChecks(const Chain& chain, SensorDriver& driver, OutputSink& outputs,
                     std::string recording)
    : detector_(events::feet_of(chain, driver.layout()), events::thresholds_of(chain.topology())),
      tap_(driver,
           [this](const Frame& f) {
             detector_.add(f);
             input_.add(f);
           }),
      input_(chain.topology(), driver.layout(), std::move(recording)),
      plausibility_(chain) {
  sinks_.add(outputs);
  sinks_.add(plausibility_);
  sinks_.add(detector_);  // gait events of feet whose contacts come from their IMUs
}

RunChecks::RunChecks(const Chain& chain, SensorDriver& driver, EstimateOutputs& outputs,
                     std::string recording)
    : RunChecks(chain, driver, static_cast<OutputSink&>(outputs), std::move(recording)) {
  events_in_set_ = true;
  outputs.add_companion(outputs.prefix() + "_events.csv", [this](std::FILE* f) {
    if (detector_.feet().empty()) return false;
    events::put_events_csv(f, detector_.feet(), detector_.events());
    return true;
  });
}

std::vector<std::string> RunChecks::finish(const std::string& prefix, std::ostream& warn) {
  if (!events_in_set_ && !detector_.feet().empty())
    events::write_events_csv(prefix + "_events.csv", detector_.feet(), detector_.events());
  std::vector<std::string> w = warnings();
  for (const auto& line : w) warn << "warning: " << line << "\n";
  return w;
}

}  // namespace kinfuse::core::eval

namespace kinfuse::core::eval {

std::string run_summary_warning(const RunSummary& s) {
  if (s.out_of_range_samples == 0 && s.reinitialisations == 0) return {};
  return std::to_string(s.out_of_range_samples) +
         " samples beyond the sensor ranges (made missing), " +
         std::to_string(s.reinitialisations) + " filter restarts after divergence (" +
         std::to_string(s.reinitialised_samples) + " samples), in " +
         std::to_string(s.affected_segments) + " segments";
}

std::vector<std::string> RunChecks::warnings() const {
  std::vector<std::string> w = input_.warnings();
  for (auto& line : plausibility_.warnings()) w.push_back(std::move(line));
  return w;
}

}  // namespace kinfuse::core::eval
