// Test support: the number of global operator new calls so far in this process. The counting
// replacements of operator new/delete live in counting_allocator.cpp (their own translation
// unit, so the compiler never inlines them into a caller and sees malloc/free pairs).
#pragma once

namespace kinfuse::filters::testing {

/// Global operator new calls (every form) since the start of the process.
long allocation_count();

}  // namespace kinfuse::filters::testing
