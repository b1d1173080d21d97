#include "kinfuse/errors.hpp"

#include <utility>

namespace kinfuse {

Error::Error(const std::string& message) : std::runtime_error(message) {}
Error::~Error() = default;

ParameterError::ParameterError(std::string key, const std::string& message)
    : Error(message), key_(std::move(key)) {}
ParameterError::~ParameterError() = default;

DataError::DataError(const std::string& message) : Error(message) {}
DataError::~DataError() = default;

UsageError::UsageError(const std::string& message) : Error(message) {}
UsageError::~UsageError() = default;

}  // namespace kinfuse
