// calibrate() on 2 minutes of a simulated 7-segment walk at 100 Hz (10 deg mounting errors,
// 3 cm lever-arm errors, soft-tissue artefacts): the fit only, the recording in memory.
#include <benchmark/benchmark.h>

#include "sim_input.hpp"

namespace {

const kinfuse::core::calib::CalibrationInput& two_minutes() {
  static const kinfuse::core::calib::CalibrationInput in = [] {
    kinfuse::sim::Walker w(kinfuse::calib_test::walk(2.0, 10.0, 0.03, 1.0, 1));
    return kinfuse::calib_test::make_input(w);
  }();
  return in;
}

void BM_CalibrateTwoMinutesSevenSegments(benchmark::State& state) {
  const auto& in = two_minutes();
  for (auto _ : state) {
    auto r = kinfuse::core::calib::calibrate(in);
    benchmark::DoNotOptimize(r);
  }
  state.counters["samples"] = static_cast<double>(in.t.size());
}
BENCHMARK(BM_CalibrateTwoMinutesSevenSegments)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
