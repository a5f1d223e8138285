// Allocation-counting harness for test binaries (link the `alloc_counter` object library, which
// also adds -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc). Every global operator new/new[]
// (all overloads) and every malloc/calloc/realloc call made from this binary's own objects is
// counted while armed; Eigen's dynamic matrices call malloc directly, hence the wrapping.
// Usage: alloc_counter::arm(); ...code under test...; CHECK(alloc_counter::disarm() == 0);
#pragma once

#include <cstdint>

namespace alloc_counter {

/// Resets the count and starts counting (all threads).
void arm() noexcept;
/// Stops counting and returns how many allocations happened since arm().
std::uint64_t disarm() noexcept;
/// Current count without stopping.
std::uint64_t count() noexcept;

}  // namespace alloc_counter
