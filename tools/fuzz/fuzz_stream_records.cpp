// Copyright meshres developers. MIT licence.
// libFuzzer target: arbitrary refinement records behind valid checksums.
// Random bytes in a stream file only ever reach the checksum test, so this
// target builds the stream itself: a fixed base (a small generated sphere,
// lossless or 10-bit quantized), then one refinement block whose sections
// are cut from the fuzzer's bytes, packed and checksummed as the writer
// does, with or without split modes and cells (first byte) and kept vertices
// by equation 4 (the top bit of the second: off) and right wings by opposition (its bit 6: off). Decoder and
// Replayer (forwards, then back to the base) must end on a valid mesh or
// report an error; a crash, a sanitizer report, another exception or an
// invalid mesh is a bug.
//
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DMESHRES_BUILD_FUZZERS=ON
//   ninja -C build-fuzz fuzz_stream_records && build-fuzz/fuzz_stream_records -max_total_time=60

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/metrics/hausdorff.h"
#include "stream/container.h"
#include "stream/replayer.h"
#include "stream/stream.h"
#include "tools/fuzz/stream_checks.h"
#include "tools/generators/generators.h"

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
namespace sd = meshres::stream::detail;

namespace {

// The file header and base block of a 2-level stream of a small sphere.
struct Seed
{
    sd::FileHeader header;
    std::string base_block;
};

Seed make_seed(int quantize_bits)
{
    gen::SphereOptions so;
    so.frequency = 6;
    const IndexedMesh sphere = gen::make_sphere(so);
    HierarchyOptions o = relative_hierarchy_options(sphere, 0.01, 2);
    o.measure_hausdorff = false;
    WriteOptions w;
    w.quantize_bits = quantize_bits;
    const std::string bytes = encode(build_hierarchy(sphere, o), w);
    Seed s;
    std::string why;
    if (!sd::parse_file_header(reinterpret_cast<const std::uint8_t*>(bytes.data()), s.header, why))
        std::abort();
    const std::vector<sd::BlockView> blocks = sd::block_views(bytes);
    if (blocks.empty())
        std::abort();
    s.base_block = bytes.substr(kFileHeaderSize, blocks[0].header.header_size + blocks[0].header.stored_size);
    return s;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 2 + kRefinementSections)
        return 0;
    static const Seed seeds[2] = {make_seed(0), make_seed(10)};
    const Seed& seed = seeds[data[0] & 1];
    const std::uint32_t records = 1 + data[1] % 64;
    // Section i gets data[2 + i] bytes (the last one the rest), in order.
    std::vector<std::string> sections(kRefinementSections);
    std::size_t at = 2 + kRefinementSections;
    for (unsigned i = 0; i < kRefinementSections; ++i)
    {
        const std::size_t n = i + 1 == kRefinementSections ? size - at : std::min<std::size_t>(data[2 + i], size - at);
        sections[i].assign(reinterpret_cast<const char*>(data + at), n);
        at += n;
    }
    try
    {
        sd::BlockHeader b;
        b.kind = BlockKind::refinement;
        b.flags = kBlockEndsLevel;
        b.level = 0;
        b.items = records;
        const std::string payload = sd::pack_sections(meshres::stream::BlockKind::refinement, sections, 1, b.raw_size);
        b.stored_size = std::uint32_t(payload.size());
        sd::FileHeader h = seed.header;
        if (data[0] & 2) // vertex splits with kept-vertex modes
            h.flags |= kFlagSplitModes;
        if ((data[0] & 4) && h.quantized()) // first vertices by rank in cells (VertexCells)
            h.cell_bits = std::uint8_t(1 + (data[0] >> 3) % 5);
        if ((data[1] & 0x80) && h.quantized()) // kept vertices by the mirror image, not equation 4
            h.flags &= std::uint16_t(~kFlagKeptByEquation4);
        if (data[1] & 0x40) // right wings by their offset in the ring, not by opposition
            h.flags &= std::uint16_t(~kFlagRightWingOpposite);
        h.blocks = 2;
        h.records = records;
        const std::string bytes = sd::serialize(h) + seed.base_block + sd::serialize_block(b, payload);

        Decoder d;
        d.feed(bytes.data(), bytes.size());
        fuzz::require_valid(d);
        fuzz::replay_there_and_back(bytes);
    }
    catch (const InputError&)
    {
    }
    catch (const InvalidArgument&)
    {
    }
    return 0;
}
