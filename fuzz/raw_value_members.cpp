// The out-of-line special members of kinfuse::RawValue for the fuzz build's patched params.hpp
// (see fuzz/CMakeLists.txt: clang 14 + libstdc++ 12 need them out of line).
#include "kinfuse/params.hpp"

namespace kinfuse {

RawValue::RawValue() = default;
RawValue::~RawValue() = default;
RawValue::RawValue(const RawValue&) = default;
RawValue::RawValue(RawValue&&) noexcept = default;
RawValue& RawValue::operator=(const RawValue&) = default;
RawValue& RawValue::operator=(RawValue&&) noexcept = default;

}  // namespace kinfuse
