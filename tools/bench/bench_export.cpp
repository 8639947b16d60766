// Copyright meshres developers. MIT licence.
// Export benchmark: bytes per level for Draco (.drc), GLB (float32), GLB
// with KHR_draco_mesh_compression, GLB with KHR_mesh_quantization and GLB
// with both (the quantized integers coded losslessly by Draco), beside
// the progressive stream's bytes for the same level (what a client must
// download to reach it, and the level's own increment over the coarser one).
// Levels are the stream's own, decoded with the public stream API. Every
// file carries normals unless --no-normals.
//
//   bench_export [--samples DIR] [--data DIR] [--levels K] [--no-normals]

#include "core/export/lod_export.h"
#include "tools/bench/bench_util.h"
#include "core/geometry/vertex_normals.h"
#include "core/hierarchy/hierarchy.h"
#include "core/io/draco_io.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/repair.h"
#include "stream/stream.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

using namespace meshres;
namespace fs = std::filesystem;

namespace {

struct Totals
{
    std::uint64_t drc = 0, glb = 0, glb_draco = 0, glb_quant = 0, glb_dquant = 0, stream_own = 0;
};

std::size_t glb_bytes(const IndexedMesh& m, bool draco, bool quantize, bool normals)
{
    GltfExportOptions o;
    o.draco = draco;
    o.quantize = quantize;
    o.normals = normals;
    GltfDocument doc;
    doc.meshes.push_back({&m, "level", {}});
    return encode_gltf(doc, o).main.size();
}

void bench(const std::string& name, const IndexedMesh& in, unsigned levels, bool normals, Totals& total)
{
    const std::string bytes = stream::encode(build_hierarchy(in, bench_util::relative_hierarchy_options(in, 0.001, levels)));

    stream::Decoder all;
    all.feed(bytes.data(), bytes.size());
    all.finish();
    // Where each level's state is complete in the stream (the base is the coarsest level).
    std::vector<std::uint64_t> level_end(all.level_count(), 0);
    for (const auto& b : all.blocks())
        if (b.ends_level && b.level < level_end.size())
            level_end[b.level] = b.offset + b.size;

    for (int k = int(all.level_count()) - 1; k >= 0; --k) {
        stream::Decoder d(static_cast<std::uint16_t>(k));
        d.feed(bytes.data(), bytes.size());
        const IndexedMesh m = d.mesh().to_indexed();
        const auto nrm = normals ? area_weighted_normals(m) : std::vector<Eigen::Vector3f>{};
        const std::size_t drc = encode_draco(m, nrm).bytes.size();
        const std::size_t glb = glb_bytes(m, false, false, normals);
        const std::size_t glb_d = glb_bytes(m, true, false, normals);
        const std::size_t glb_q = glb_bytes(m, false, true, normals);
        const std::size_t glb_dq = glb_bytes(m, true, true, normals);
        const std::uint64_t to = level_end[std::size_t(k)];
        const std::uint64_t from = std::size_t(k) + 1 < level_end.size() ? level_end[std::size_t(k) + 1] : 0;
        std::printf("%-30s %5d %8zu %8zu %9zu %9zu %9zu %9zu %9zu %10llu %10llu\n", name.c_str(), k, m.n_vertices(),
                    m.n_faces(), drc, glb, glb_d, glb_q, glb_dq, (unsigned long long)to,
                    (unsigned long long)(to - from));
        total.drc += drc;
        total.glb += glb;
        total.glb_draco += glb_d;
        total.glb_quant += glb_q;
        total.glb_dquant += glb_dq;
        total.stream_own += to - from;
    }
    std::printf("%-30s %5s %8s %8s %9s %9s %9s %9s %9s %10zu %10s\n", name.c_str(), "all", "", "", "", "", "", "", "",
                bytes.size(), "(+input)");
}

} // namespace

int main(int argc, char** argv)
{
    std::string samples = "samples", data = "../shared/data";
    unsigned levels = 4;
    bool normals = true;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--no-normals"))
            normals = false;
        else if (i + 1 < argc && !std::strcmp(argv[i], "--samples"))
            samples = argv[++i];
        else if (i + 1 < argc && !std::strcmp(argv[i], "--data"))
            data = argv[++i];
        else if (i + 1 < argc && !std::strcmp(argv[i], "--levels"))
            levels = unsigned(std::atoi(argv[++i]));
    }
    std::printf("bytes per level (normals %s; .drc: Draco -qp 14 -qn 10 -cl 7; stream_to: bytes from the start of "
                "the stream to the end of the level, stream_own: the level's own blocks)\n",
                normals ? "on" : "off");
    std::printf("%-30s %5s %8s %8s %9s %9s %9s %9s %9s %10s %10s\n", "mesh", "level", "verts", "faces", "drc", "glb",
                "glb+draco", "glb+quant", "glb+d+q", "stream_to", "stream_own");
    Totals total;
    for (const std::string& dir : {samples, data}) {
        if (!fs::is_directory(dir))
            continue;
        std::vector<fs::path> files;
        for (const auto& e : fs::directory_iterator(dir))
            if (e.path().extension() == ".off")
                files.push_back(e.path());
        std::sort(files.begin(), files.end());
        for (const fs::path& p : files) {
            bench(p.parent_path().filename().string() + "/" + p.stem().string(), bench_util::read_repaired(p), levels, normals,
                  total);
        }
    }
    std::printf("%-30s %5s %8s %8s %9llu %9llu %9llu %9llu %9llu %10s %10llu\n", "total", "", "", "",
                (unsigned long long)total.drc, (unsigned long long)total.glb, (unsigned long long)total.glb_draco,
                (unsigned long long)total.glb_quant, (unsigned long long)total.glb_dquant, "",
                (unsigned long long)total.stream_own);
}
