// The SDK's error types. Every error a plugin or the host reports is one of these (or derived
// from one), with a message that names the file, line, parameter or plugin it concerns.
// Their type information lives in the SDK library, so a host catches by type what a plugin
// threw from another shared library.
#pragma once

#include <stdexcept>
#include <string>

#include "kinfuse/export.hpp"

namespace kinfuse {

/// Base of every kinfuse error.
class KINFUSE_SDK_EXPORT Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  ~Error() override;
};

/// A parameter value that does not match its declaration (wrong type, out of range, unknown
/// key, missing required key). The message names the key and the expected form.
class KINFUSE_SDK_EXPORT ParameterError : public Error {
 public:
  /// `key` is the parameter's name as written in the configuration.
  ParameterError(std::string key, const std::string& message);
  ~ParameterError() override;
  /// The offending parameter key.
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// Malformed or unusable input data: a recording, a configuration, a description file.
/// The message names the file and, where there is one, the line and column.
class KINFUSE_SDK_EXPORT DataError : public Error {
 public:
  explicit DataError(const std::string& message);
  ~DataError() override;
};

/// A plugin was used against its documented contract (e.g. step() before initialise()).
class KINFUSE_SDK_EXPORT UsageError : public Error {
 public:
  explicit UsageError(const std::string& message);
  ~UsageError() override;
};

}  // namespace kinfuse
