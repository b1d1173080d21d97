// engine_loop: the chain engine as a library, driven sample by sample, as a wearable-robot
// controller would use it. It builds the chain from a topology file and the layout of its
// input, starts it up from a still period, then calls Chain::step() once per frame and prints
// the root in use and the joint angles. Here the frames come from a recording read through a
// SensorDriver plugin; a controller would fill the same kinfuse::Frame from its own sensors.
//
//   engine_loop TOPOLOGY RECORDING [--set key=value]...
#include <cstdio>
#include <exception>
#include <numbers>
#include <string>
#include <vector>

#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/topology.hpp"

int main(int argc, char** argv) {
  using namespace kinfuse;
  if (argc < 3) {
    std::fprintf(stderr, "usage: engine_loop TOPOLOGY RECORDING [--set key=value]...\n");
    return 2;
  }
  try {
    core::TopologyRequest request;
    request.topology = argv[1];
    request.recording = std::filesystem::path(argv[2]);
    for (int i = 3; i + 1 < argc; i += 2) {
      if (std::string(argv[i]) == "--set") request.overrides.emplace_back(argv[i + 1]);
    }

    // 1. Plugins and the source of frames (here: the wide-CSV driver).
    core::PluginLoader loader(core::PluginLoader::default_search_paths());
    auto driver = loader.create<SensorDriver>("csv", RawParams{}, "csv driver");
    driver->open(argv[2]);

    // 2. The chain: topology + recording description + overrides, checked before any data.
    const core::Topology topology =
        core::assemble_topology(request, driver->recording_description());
    core::Chain chain(topology, driver->layout(), loader, argv[2]);

    // 3. Start-up: average the still period (segment frame) and initialise (eqs 12-13).
    Frame frame;
    frame.resize_for(driver->layout());
    core::StillAccumulator still = chain.make_still_accumulator();
    std::vector<Frame> first;  // kept so they can be stepped too
    while (driver->read(frame)) {
      first.push_back(frame);
      still.add(frame);
      if (frame.t - first.front().t >= topology.startup.still_seconds) break;
    }
    if (first.empty()) throw DataError("empty recording");
    const double dt0 = still.frames() > 1 ? still.mean_dt() : 0.01;
    chain.initialise(still.result(), first.front().t - dt0);

    // 4. The loop: one step per frame; step() allocates nothing and does no I/O.
    std::size_t n = 0;
    auto report = [&](const core::ChainOutput& out) {
      if (n++ % 100 != 0) return;  // print once a second at 100 Hz
      std::printf("t=%8.3f root=%-8.*s%s", out.t, static_cast<int>(out.root_name.size()),
                  out.root_name.data(), out.no_load ? " (no load)" : "");
      for (std::size_t j = 0; j < chain.joint_count(); ++j) {
        std::printf("  %s flex=%7.2f", chain.joint_name(j).c_str(),
                    out.joint_angles[j].x() * 180.0 / std::numbers::pi);
      }
      std::printf("\n");
    };
    for (const Frame& f : first) report(chain.step(f));
    while (driver->read(frame)) report(chain.step(frame));
    std::printf("%zu steps\n", n);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "engine_loop: %s\n", e.what());
    return 1;
  }
}
