// Everything the Filter plugins share, for a filter that wants all of it: quaternion algebra
// (quaternion_algebra.hpp), the omega_dot differentiator of eq 18 (rate_differentiator.hpp),
// the per-sensor input checks (input_validity.hpp), the start-up of eqs 12-13 (startup.hpp),
// the measurement gates, disturbance and rest detectors (measurement_gates.hpp) and the
// parameter table that binds each ParamSpec to a settings member (param_binding.hpp).
#pragma once

#include "kinfuse_filters/input_validity.hpp"
#include "kinfuse_filters/measurement_gates.hpp"
#include "kinfuse_filters/param_binding.hpp"
#include "kinfuse_filters/quaternion_algebra.hpp"
#include "kinfuse_filters/rate_differentiator.hpp"
#include "kinfuse_filters/startup.hpp"
