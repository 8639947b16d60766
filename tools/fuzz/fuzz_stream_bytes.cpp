// Copyright meshres developers. MIT licence.
// libFuzzer target: whole stream files, every checksum made valid again.
// Random bytes only ever reach the checksum test, so before decoding this
// target writes the current version into the file header and recomputes
// its checksum and that of every block header it can parse: mutations then
// reach the varint block headers, the section tables and their dictionary
// masks, the zstd frames (with and without the format's dictionaries), the
// base and the records. The Decoder (fed in two pieces, cut where the first
// byte says) and the Replayer (forwards to the end, back to the base) must
// end on a valid mesh or report an error; a crash, a sanitizer report,
// another exception or an invalid mesh is a bug.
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
    try
    {
        Decoder d;
        d.feed(s.data(), std::min(cut, s.size()));
        if (cut < s.size())
            d.feed(s.data() + cut, s.size() - cut);
        fuzz::require_valid(d);
    }
    catch (const InputError&)
    {
    }
    try
    {
        fuzz::replay_there_and_back(s);
    }
    catch (const InputError&)
    {
    }
    return 0;
}
