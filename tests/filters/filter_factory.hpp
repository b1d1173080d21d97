// Test support: the five Filter plugins made from their default (or overridden) parameters.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "kinfuse/params.hpp"
#include "kinfuse_filters/complementary.hpp"
#include "kinfuse_filters/gyro_integration.hpp"
#include "kinfuse_filters/mekf.hpp"
#include "kinfuse_filters/quat_rate_ekf.hpp"

namespace kinfuse::filters::testing {

/// Default Params of class T with `overrides` applied.
template <class T>
Params params_of(std::vector<std::pair<std::string, ParamValue>> overrides = {}) {
  Params p = defaults("test", T::parameters());
  for (auto& [k, v] : overrides) p.set(k, v);
  return p;
}

/// The plugin `name` ("model_ekf", ...) from its defaults plus overrides.
inline std::unique_ptr<Filter> make_filter(
    const std::string& name, std::vector<std::pair<std::string, ParamValue>> overrides = {}) {
  if (name == "model_ekf") return std::make_unique<ModelEkf>(params_of<ModelEkf>(overrides));
  if (name == "gravity_ekf") return std::make_unique<GravityEkf>(params_of<GravityEkf>(overrides));
  if (name == "mekf") return std::make_unique<Mekf>(params_of<Mekf>(overrides));
  if (name == "gyro_integration") {
    return std::make_unique<GyroIntegration>(params_of<GyroIntegration>(overrides));
  }
  if (name == "complementary") {
    return std::make_unique<Complementary>(params_of<Complementary>(overrides));
  }
  return nullptr;
}

/// All five plugin names.
inline const std::vector<std::string>& all_filter_names() {
  static const std::vector<std::string> names = {"model_ekf", "gravity_ekf", "mekf",
                                                 "gyro_integration", "complementary"};
  return names;
}

}  // namespace kinfuse::filters::testing
