// Test support: counting replacements of the global operator new/delete (every form), so that a
// test asserts that a per-step call allocates nothing. Link the `kinfuse_test_alloc_counter`
// object library into a test executable to install them for that whole executable.
#pragma once

namespace kinfuse::testing {

/// Global operator new calls (every form) since the start of the process.
long allocation_count();

}  // namespace kinfuse::testing
