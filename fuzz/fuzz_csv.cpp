// Fuzz target: the wide-CSV recording reader (plugins/drivers/csv), header and rows, to the end.
// Any kinfuse::Error is a clean rejection; anything else (crash, sanitizer report, another
// exception type, a non-finite time accepted) is a finding.
#include <cmath>
#include <cstdlib>

#include "fuzz_common.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse_csv/csv_driver.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = kinfuse::fuzz::scratch_file(data, size, ".csv");
  try {
    kinfuse::csv::CsvDriver driver(kinfuse::defaults("csv", kinfuse::csv::CsvDriver::parameters()));
    driver.open(path);
    kinfuse::Frame frame;
    frame.resize_for(driver.layout());
    double t_prev = -INFINITY;
    for (int rows = 0; rows < 100000 && driver.read(frame); ++rows) {
      // The reader promises finite, strictly increasing times.
      if (!std::isfinite(frame.t) || !(frame.t > t_prev)) std::abort();
      t_prev = frame.t;
    }
  } catch (const kinfuse::Error&) {
  }
  return 0;
}
