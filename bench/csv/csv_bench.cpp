// The csv driver's time. read_shared: the shared recordings (../shared/data, read in place), each
// iteration opens one file and reads it to its last row; items_per_second counts rows.
// open_wide_header: a recording whose header has N columns (N/7 IMUs of six columns and one
// unrecognised column each) and one row, opened; the fitted complexity should be O(N).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "kinfuse/params.hpp"
#include "kinfuse_csv/csv_driver.hpp"
#include "wide_recording.hpp"

namespace {

const char* const kFiles[] = {
    "broad/02_undisturbed_slow_rotation_B.csv",
    "broad/07_undisturbed_fast_rotation_B.csv",
    "broad/16_undisturbed_fast_translation_B.csv",
    "broad/30_disturbed_stationary_magnet_C.csv",
    "diodem_arm/trial1.csv",
    "repoimu/tstick_test02_trial1.csv",
    "repoimu/pendulum_test03_trial1.csv",
};

void read_shared(benchmark::State& state) {
  const std::string path =
      std::string(KINFUSE_SHARED_DIR) + "/data/" + kFiles[static_cast<std::size_t>(state.range(0))];
  state.SetLabel(kFiles[static_cast<std::size_t>(state.range(0))]);
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("shared data missing: " + path).c_str());
    return;
  }
  long rows = 0;
  for (auto _ : state) {
    kinfuse::csv::CsvDriver driver(kinfuse::defaults("csv", kinfuse::csv::CsvDriver::parameters()));
    driver.open(path);
    kinfuse::Frame frame;
    frame.resize_for(driver.layout());
    rows = 0;
    while (driver.read(frame)) ++rows;
    benchmark::DoNotOptimize(frame.t);
  }
  state.SetItemsProcessed(state.iterations() * rows);
  state.counters["rows"] = static_cast<double>(rows);
}
BENCHMARK(read_shared)
    ->DenseRange(0, static_cast<int>(std::size(kFiles)) - 1)
    ->Unit(benchmark::kMillisecond);

/// Writes a recording of `imus` IMUs with a header of 7 * imus + 1 columns; returns its path.
std::filesystem::path wide_recording(long imus) {
  const auto path =
      std::filesystem::temp_directory_path() /
      ("kinfuse_bench_csv_" + std::to_string(::getpid()) + "_" + std::to_string(imus) + ".csv");
  std::ofstream(path, std::ios::binary) << kinfuse::csv::testing::wide_recording_text(imus);
  return path;
}

void open_wide_header(benchmark::State& state) {
  const long columns = state.range(0);
  const auto path = wide_recording(columns / 7);
  for (auto _ : state) {
    kinfuse::csv::CsvDriver driver(kinfuse::defaults("csv", kinfuse::csv::CsvDriver::parameters()));
    driver.open(path.string());
    benchmark::DoNotOptimize(driver.layout().imu_sources.size());
  }
  state.SetComplexityN(columns);
  std::filesystem::remove(path);
}
BENCHMARK(open_wide_header)
    ->RangeMultiplier(4)
    ->Range(3136, 200704)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

}  // namespace

BENCHMARK_MAIN();
