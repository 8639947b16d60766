// Copyright meshres developers. MIT licence.
#pragma once
// What the stream fuzzers require of every input: the Decoder and the
// Replayer end on a valid mesh or report an error. Anything else is a bug,
// and abort() makes libFuzzer keep the input.

#include "core/surface_mesh.h"
#include "stream/replayer.h"
#include "stream/stream.h"

#include <cstdlib>
#include <string>

namespace meshres::fuzz {

inline void require_valid(const SurfaceMesh& m)
{
    std::string why;
    if (!m.is_valid(&why))
        std::abort(); // a decoder left an invalid mesh: a bug
}

/// The Decoder's mesh after `d` took its bytes, if it has one, is valid.
inline void require_valid(stream::Decoder& d)
{
    d.finish();
    if (d.has_mesh())
        require_valid(d.mesh());
}

/// The Replayer forwards over every record it can reach, then back to the
/// base, on a valid mesh at both ends. \throws InputError as Replayer does.
inline void replay_there_and_back(const std::string& bytes)
{
    stream::Replayer r(bytes, "fuzz");
    r.step_to(r.records_available());
    require_valid(r.mesh());
    r.step_to(0);
    require_valid(r.mesh());
}

} // namespace meshres::fuzz
