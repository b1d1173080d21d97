// The gait events file, `t_s,foot,insole,side,event` (events_csv.hpp).
#include "kinfuse_core/events_csv.hpp"

#include <cstdio>

#include "kinfuse_core/atomic_file.hpp"

namespace kinfuse::core::events {

void put_events_csv(std::FILE* f, const std::vector<FootSource>& feet,
                    const std::vector<GaitEvent>& events) {
  std::fputs("t_s,foot,insole,side,event\n", f);
  for (const GaitEvent& e : events) {
    const FootSource& foot = feet[e.foot];
    std::fprintf(f, "%.6f,%s,%s,%s,%s\n", e.t, foot.segment.c_str(),
                 foot.insole.empty() ? "imu" : foot.insole.c_str(),
                 foot.side > 0 ? "right" : (foot.side < 0 ? "left" : "unknown"), to_string(e.kind));
  }
}

void write_events_csv(const std::filesystem::path& path, const std::vector<FootSource>& feet,
                      const std::vector<GaitEvent>& events) {
  AtomicFile file(path);
  put_events_csv(file.stream(), feet, events);
  file.commit();
}

}  // namespace kinfuse::core::events
