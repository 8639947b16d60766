// Copyright meshres developers. MIT licence.
// Hierarchy benchmark (paper §4): per mesh and level, faces, measured median
// and its ratio to the previous level (the paper's doubling check), the
// normalizer's bound, the measured two-sided Hausdorff distance to the input
// and C_k, plus build seconds. L0 = 2x, C_0 = 0.1% of the diagonal unless
// given.
//
//   bench_hierarchy [--data DIR] [--levels K] [--growth G] [--c0 FRACTION] [--mesh NAME]...

#include "core/hierarchy/hierarchy.h"
#include "tools/bench/bench_util.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "core/repair.h"
#include "tools/generators/generators.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

using namespace meshres;

namespace {

struct Args
{
    std::string data = MESHRES_SHARED_DATA_DIR;
    unsigned levels = 4;
    double growth = 0; // 0 = the library's default
    double c0 = 0.001;
    std::vector<std::string> meshes;
};

void bench(const std::string& name, const IndexedMesh& in, const Args& a)
{
    HierarchyOptions o = bench_util::relative_hierarchy_options(in, a.c0, a.levels);
    if (a.growth > 0)
        o.shape_change_growth = a.growth;
    const auto t0 = std::chrono::steady_clock::now();
    Hierarchy h = build_hierarchy(in, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double diag = bbox_diagonal(in);
    std::printf("%s: %zu faces, %zu levels, build %.2f s\n", name.c_str(), in.n_faces(), h.levels.size(), seconds);
    std::printf("  %5s %8s %10s %8s %8s %9s %9s %9s\n", "level", "faces", "median/L", "ratio", "iqr/med",
                "bound%", "hausd%", "C_k%");
    for (std::size_t k = 0; k < h.levels.size(); ++k)
    {
        const HierarchyLevel& l = h.levels[k];
        const double hd = hausdorff(extract_level(h, k), in).distance;
        const double ratio = k ? l.edges.median / h.levels[k - 1].edges.median : 0.0;
        std::printf("  %5zu %8zu %10.3f %8.3f %8.3f %9.4f %9.4f %9.4f\n", k, l.faces,
                    l.edges.median / l.resolution_target, ratio, l.edges.relative_spread(), 100 * l.bound / diag,
                    100 * hd / diag, 100 * l.max_shape_change / diag);
    }
    std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv)
{
    Args a;
    for (int i = 1; i < argc; ++i)
    {
        const std::string s = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc)
            {
                std::fprintf(stderr, "%s needs a value\n", s.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (s == "--data")
            a.data = next();
        else if (s == "--levels")
            a.levels = unsigned(std::stoul(next()));
        else if (s == "--growth")
            a.growth = std::stod(next());
        else if (s == "--c0")
            a.c0 = std::stod(next());
        else if (s == "--mesh")
            a.meshes.push_back(next());
        else
        {
            std::fprintf(stderr, "usage: bench_hierarchy [--data DIR] [--levels K] [--growth G] [--c0 F] [--mesh NAME]...\n");
            return 2;
        }
    }
    if (a.meshes.empty())
        a.meshes = {"femur", "fandisk", "cylinder_locally_refined", "elephant-with-holes", "three_peaks",
                    "blobby", "knot1", "camel"};
    for (const std::string& name : a.meshes)
    {
        const std::filesystem::path p = std::filesystem::path(a.data) / (name + ".off");
        if (!std::filesystem::exists(p))
        {
            std::printf("%s: skipped (%s not found)\n", name.c_str(), p.string().c_str());
            continue;
        }
        bench(name, bench_util::read_repaired(p), a);
    }
    gen::SphereOptions so;
    so.frequency = 60;
    so.unevenness = 2.0f;
    so.bump_amplitude = 0.05f;
    bench("bumpy sphere (generated)", gen::make_sphere(so), a);
    return 0;
}
