// Copyright meshres developers. MIT licence.
// libFuzzer target: whole stream files, every checksum made valid again.
// Random bytes only ever reach the checksum test, so before decoding this
// target writes the current version into the file header and recomputes
// its checksum and that of every block header it can parse: mutations then
// reach the varint block headers, the section tables and their dictionary
// masks, the zstd frames (with and without the format's dictionaries), the
// base and the records. The Decoder (fed in two pieces, cut where the first
// byte says) and the Replayer (forwards to the end, back to the base) must
// end on a valid mesh or report an error, and agree on whether the stream
// is whole and intact; a crash, a sanitizer report, another exception, an
// invalid mesh or a disagreement is a bug.
//
// Seed it with real streams behind one byte, e.g. of generated meshes:
//   for o in "" "--quantize 14" "--quantize 10 --placement endpoint"; do
//     meshres sample sphere -n 600 -o s.ply && meshres build s.ply -o s.mrs $o &&
//     { printf '\x80'; cat s.mrs; } > corpus/$RANDOM; done  # the first byte: where the Decoder cuts
//   build-fuzz/fuzz_stream_bytes -max_total_time=300 corpus

#include "core/error.h"
#include "stream/container.h"
#include "stream/format.h"
#include "stream/replayer.h"
#include "stream/stream.h"
#include "tools/fuzz/stream_checks.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace meshres;
using namespace meshres::stream;
namespace sd = meshres::stream::detail;

namespace {

// The checksums the format asks for, over the (mutated) bytes.
void rechecksum(std::string& s)
{
    if (s.size() < kFileHeaderSize)
        return;
    std::memcpy(s.data() + 4, &kVersion, 2);
    auto* p = reinterpret_cast<std::uint8_t*>(s.data());
    const std::uint32_t file_sum = sd::file_header_checksum(p);
    std::memcpy(p + kFileHeaderSize - 4, &file_sum, 4);
    // Checksum bytes do not change how the headers parse.
    for (const sd::BlockView& b : sd::block_views(s))
    {
        const std::uint32_t sum = sd::block_checksum(b.at, b.header);
        std::memcpy(p + b.offset + b.header.header_size - 4, &sum, 4);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 2)
        return 0;
    const std::size_t cut = std::size_t(data[0]) * (size - 1) / 255; // where the Decoder's first piece ends
    std::string s(reinterpret_cast<const char*>(data + 1), size - 1);
    rechecksum(s);
    // The two readers must also agree on whether the stream is whole and
    // intact, and then on its finest state's counts.
    bool decoder_clean = false, replayer_clean = false;
    std::size_t decoder_counts[2] = {0, 0};
    try
    {
        Decoder d;
        d.feed(s.data(), std::min(cut, s.size()));
        if (cut < s.size())
            d.feed(s.data() + cut, s.size() - cut);
        fuzz::require_valid(d);
        decoder_clean = d.complete() && d.error().empty();
        if (decoder_clean)
            decoder_counts[0] = d.mesh().n_vertices(), decoder_counts[1] = d.mesh().n_faces();
    }
    catch (const InputError&)
    {
    }
    try
    {
        Replayer r(s, "fuzz");
        const bool reached = r.step_to(r.records_available());
        fuzz::require_valid(r.mesh());
        replayer_clean = reached && r.complete() && r.error().empty();
        if (replayer_clean &&
            (r.mesh().n_vertices() != decoder_counts[0] || r.mesh().n_faces() != decoder_counts[1]))
            std::abort(); // the readers reached different finest states
        r.step_to(0);
        fuzz::require_valid(r.mesh());
    }
    catch (const InputError&)
    {
    }
    if (decoder_clean != replayer_clean)
        std::abort(); // one reader accepted what the other refused
    return 0;
}
