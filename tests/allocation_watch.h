// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The largest single request to the global operator new, for tests that a
/// reader allocates nothing sized by an untrusted count (tests/main.cpp
/// replaces operator new and delete in the test binary: a count, no timing).

#include <cstddef>

namespace meshres::test {

/// The largest size asked of operator new (any thread) since the last reset.
std::size_t largest_allocation();
void reset_largest_allocation();

} // namespace meshres::test
