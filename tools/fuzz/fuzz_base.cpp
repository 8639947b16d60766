// Copyright meshres developers. MIT licence.
// libFuzzer target: the base mesh decoder (stream/FORMAT.md, "Base payload")
// on arbitrary sections, as a base block behind a valid checksum would give
// them. decode_base must return false or a mesh that is either an oriented
// manifold or refused by build_surface_mesh with InvalidArgument, as the
// reader does; a crash, a hang, a sanitizer report or another exception is a
// bug. The first byte chooses lossless or 10-bit positions, the next four
// the vertex and face counts, three more the lengths of sections 0-2 (the
// raw bits get the rest).
//
//   ninja -C build-fuzz fuzz_base && build-fuzz/fuzz_base -max_total_time=60

#include "core/error.h"
#include "core/surface_mesh.h"
#include "stream/base_codec.h"
#include "stream/format.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
namespace sd = meshres::stream::detail;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 8)
        return 0;
    const Quantization q = (data[0] & 1) ? Quantization::over_box(10, Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 1, 1))
                                         : Quantization{};
    const std::uint32_t vertices = std::uint32_t(data[1]) | std::uint32_t(data[2]) << 8;
    const std::uint32_t faces = std::uint32_t(data[3]) | std::uint32_t(data[4]) << 8;
    std::vector<std::string> sections(kBaseSections);
    std::size_t at = 8;
    for (unsigned i = 0; i < kBaseSections; ++i)
    {
        const std::size_t n = i + 1 == kBaseSections ? size - at : std::min<std::size_t>(data[5 + i], size - at);
        sections[i].assign(reinterpret_cast<const char*>(data + at), n);
        at += n;
    }
    sd::BaseMesh out;
    std::string why;
    if (!sd::decode_base(sections, vertices, faces, q, out, why))
        return 0;
    if (out.mesh.n_faces() != faces || out.mesh.n_vertices() != vertices)
        __builtin_trap();
    try
    {
        (void)build_surface_mesh(out.mesh);
    }
    catch (const InvalidArgument&)
    {
    }
    return 0;
}
