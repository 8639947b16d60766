// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Minimal fork-join over contiguous index chunks with std::thread, shared by
/// the metrics. Internal: not part of the public API.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace meshres::detail {

/// `requested` threads, or the hardware concurrency (at least 1) when 0.
inline unsigned resolve_threads(unsigned requested)
{
    if (requested > 0)
        return requested;
    return std::max(1u, std::thread::hardware_concurrency());
}

/// Calls body(begin, end, chunk) for `chunks` contiguous, near-equal pieces
/// of [0, n); chunk 0 runs on the calling thread. The first exception thrown
/// by any chunk is rethrown after all have finished. With chunks <= 1 (or
/// tiny n) everything runs inline.
template <class Body>
void parallel_chunks(std::size_t n, unsigned chunks, Body&& body)
{
    chunks = static_cast<unsigned>(std::clamp<std::size_t>(n, 1, std::max(1u, chunks)));
    if (chunks == 1)
    {
        body(std::size_t{0}, n, 0u);
        return;
    }
    std::vector<std::exception_ptr> errors(chunks);
    std::vector<std::thread> workers;
    workers.reserve(chunks - 1);
    const auto run = [&](unsigned c) {
        try
        {
            body(n * c / chunks, n * (c + 1) / chunks, c);
        }
        catch (...)
        {
            errors[c] = std::current_exception();
        }
    };
    for (unsigned c = 1; c < chunks; ++c)
        workers.emplace_back(run, c);
    run(0);
    for (std::thread& t : workers)
        t.join();
    for (const std::exception_ptr& e : errors)
        if (e)
            std::rethrow_exception(e);
}

} // namespace meshres::detail
