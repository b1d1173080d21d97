// The start-up of a run from a driver (paper eqs 12-13 over the first still period), shared by
// run_recording() (chain.hpp) and the smoothers (offline.hpp).
#pragma once

#include <vector>

#include "kinfuse/sensor_driver.hpp"
#include "kinfuse/types.hpp"
#include "kinfuse_core/chain.hpp"

namespace kinfuse::core {

/// What start_up() read: the frames of the first still_seconds (Topology::startup), buffered to
/// be stepped first, and the frame after them.
struct StartUp {
  std::vector<Frame> still_frames;  ///< the still period's frames, in time order
  Frame next;                       ///< the first frame after them (valid while `more`)
  bool more = false;                ///< false when the recording ended inside the still period
  double t_first = 0.0;             ///< time of the first frame, s
  double dt0 = 0.0;                 ///< the first step's dt: the mean still spacing, s
};

/// Reads the still period from an opened `driver`, averages it (StillAccumulator) and
/// initialises `chain` with t_previous = t_first - dt0. Throws DataError for an empty recording
/// or a time that does not increase in the still period.
StartUp start_up(Chain& chain, SensorDriver& driver);

}  // namespace kinfuse::core
