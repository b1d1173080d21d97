// A counting replacement of the global allocator for this test binary, so that tests can assert
// that a per-step call allocates nothing.
#pragma once

namespace kinfuse::testing {
/// Number of calls to the global operator new so far in this process.
long allocation_count();
}  // namespace kinfuse::testing
