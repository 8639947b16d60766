// Copyright meshres developers. MIT licence.
// Normalizer benchmark: per mesh, triangles in/out, seconds (median of
// --repeat runs), input triangles per second, resolution, spread,
// iqr/median, two-sided Hausdorff, at L0 = 2x and C_MAX = 0.1% of the
// diagonal. Runs the shared meshes (when present) and a generated smooth,
// unevenly tessellated mesh of >= 1M triangles. Peak RSS is reported per
// process (run with --only-generated for the 1M figure alone).
// --spread-ratio sets LD = R·L0 (default 0.5, the CLI's), to measure the
// narrow spreads a 3-D vision user asks for; --no-generated skips the 1M mesh.
//
//   bench_normalize [--data DIR] [--repeat N] [--triangles N] [--spread-ratio R] [--only-generated | --no-generated]

#include "core/io/mesh_io.h"
#include "tools/bench/bench_util.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/normalize/normalizer.h"
#include "core/repair.h"
#include "tools/generators/generators.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace meshres;

namespace {

long peak_rss_kib()
{
    std::ifstream f("/proc/self/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("VmHWM:", 0) == 0)
            return std::stol(line.substr(6));
    return -1;
}

long g_peak_after_normalize = -1;
double g_spread_ratio = 0.5;

void bench(const std::string& name, const IndexedMesh& in, int repeat)
{
    NormalizeOptions o = relative_normalize_options(in, 2.0, 0.001);
    o.spread = g_spread_ratio * o.resolution;
    std::vector<double> times;
    IndexedMesh out;
    NormalizeReport r;
    for (int i = 0; i < repeat; ++i)
    {
        const auto t0 = std::chrono::steady_clock::now();
        SurfaceMesh m = build_surface_mesh(in);
        r = normalize(m, o);
        out = m.to_indexed();
        times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    g_peak_after_normalize = peak_rss_kib();
    std::sort(times.begin(), times.end());
    const double t = times[times.size() / 2];
    // The input's statistics after the peak is read: a second edge list
    // before normalize left about 10 MB of the allocator's heap resident
    // on the 1M-triangle mesh, which the peak then counted.
    const EdgeLengthStats s0 = edge_length_stats(in), s1 = edge_length_stats(out);
    const HausdorffResult h = hausdorff(out, in);
    std::printf("%-28s %9zu %9zu %8.3f %10.0f %10.4g %+7.1f%% %10.4g %6.3f %6.3f %9.3f%% %9.3f%%\n", name.c_str(),
                in.n_faces(), out.n_faces(), t, in.n_faces() / t, s1.median,
                100 * (s1.median - o.resolution) / o.resolution, s1.spread, s0.relative_spread(),
                s1.relative_spread(), 100 * h.distance / bbox_diagonal(in), 100 * o.max_shape_change / bbox_diagonal(in));
    std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv)
{
    std::string data = "../shared/data";
    int repeat = 3;
    std::size_t triangles = 1'000'000;
    bool only_generated = false, no_generated = false;
    for (int i = 1; i < argc; ++i)
    {
        if (!std::strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
            repeat = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--triangles") && i + 1 < argc)
            triangles = std::strtoull(argv[++i], nullptr, 10);
        else if (!std::strcmp(argv[i], "--spread-ratio") && i + 1 < argc)
            g_spread_ratio = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--only-generated"))
            only_generated = true;
        else if (!std::strcmp(argv[i], "--no-generated"))
            no_generated = true;
        else
        {
            std::fprintf(stderr,
                         "usage: %s [--data DIR] [--repeat N] [--triangles N] [--spread-ratio R] "
                         "[--only-generated | --no-generated]\n",
                         argv[0]);
            return 2;
        }
    }
    if (!(g_spread_ratio > 0 && g_spread_ratio < 2))
    {
        std::fprintf(stderr, "--spread-ratio must be in (0, 2) (LD < 2 L0)\n");
        return 2;
    }
    std::printf("%-28s %9s %9s %8s %10s %10s %8s %10s %6s %6s %10s %10s\n", "mesh", "tris_in", "tris_out", "sec",
                "in_tris/s", "median", "vs_L0", "spread", "iqr/m0", "iqr/m", "hausdorff", "C_MAX");
    if (!only_generated)
        for (const char* n : {"femur", "fandisk", "cylinder_locally_refined", "elephant-with-holes", "three_peaks",
                              "blobby", "knot1", "camel", "anchor_dense"})
        {
            const std::filesystem::path p = std::filesystem::path(data) / (std::string(n) + ".off");
            if (!std::filesystem::exists(p))
                continue;
            bench(n, bench_util::read_repaired(p), repeat);
        }
    if (no_generated)
        return 0;
    const IndexedMesh big = gen::make_sphere(gen::benchmark_sphere_options(triangles));
    bench("generated smooth sphere", big, 1);
    std::printf("peak RSS through the last normalize %ld KiB (%.0f bytes per input triangle of the generated mesh; "
                "run with --only-generated for that mesh alone)\n",
                g_peak_after_normalize, 1024.0 * g_peak_after_normalize / double(big.n_faces()));
}
