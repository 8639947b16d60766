// Copyright meshres developers. MIT licence.
// Stream benchmark, per mesh: hierarchy build and encode seconds; stream
// bytes and bits per finest vertex, lossless and quantized to 14 bits, next
// to draco_encoder -qp 14 -cl 7 on the input; the 14-bit stream of the
// levels alone (build --stop-at-level-0) next to Draco on the finest level,
// level 0; replay records per second (median of 9), also of the 14-bit
// stream ordered tile by tile; extract-to-level-0
// from the .mrs file next to reading the same level from binary PLY; and one
// normalize pass with level 0's options next to the full build of a 14-bit
// stream (hierarchy and encoding: the issue asks for at most 5× on 1M
// triangles).
//
// Each mesh gets a row per collapse placement (equation 4, "plane";
// half-edge collapses, "endpoint"; "hybrid", CollapsePlacement::hybrid),
// measured one after the other.
//
//   bench_stream [--data DIR] [--samples DIR] [--levels K] [--rounds R] [--coarse-rounds R]
//                [--placement plane|endpoint|hybrid|all] [--triangles N] [--repeat N] [--only NAME]

#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "core/normalize/normalizer.h"
#include "core/repair.h"
#include "core/surface_mesh.h"
#include "tools/bench/bench_util.h"
#include "stream/replayer.h"
#include "stream/stream.h"
#include "tools/generators/generators.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

using namespace meshres;
namespace fs = std::filesystem;

namespace {

double now()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <class F>
double median_seconds(int n, F&& f)
{
    std::vector<double> t;
    for (int i = 0; i < n; ++i)
    {
        const double t0 = now();
        f();
        t.push_back(now() - t0);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

// draco_encoder at -qp 14 -cl 7 on `m` written as PLY; -1 when it is not installed.
long draco_bytes(const IndexedMesh& m, const fs::path& dir)
{
    const fs::path ply = dir / "draco_in.ply", drc = dir / "draco_out.drc";
    fs::remove(drc);
    write_mesh(ply, m);
    const std::string cmd =
        "draco_encoder -i " + ply.string() + " -o " + drc.string() + " -qp 14 -cl 7 > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0 || !fs::exists(drc))
        return -1;
    return long(fs::file_size(drc));
}

struct Options
{
    unsigned levels = 4, rounds = 5, coarse_rounds = 1;
    std::vector<CollapsePlacement> placements = {CollapsePlacement::plane_projection, CollapsePlacement::endpoint,
                                                 CollapsePlacement::hybrid};
    int repeat = 9;
};

// Records per second of a full replay through the Replayer (what a viewer
// uses; no undo journal), index and base included, for each stream. A
// small mesh replays in about a millisecond, where one run's timing is
// mostly the machine's noise, so each timed sample repeats the replay for
// at least 50 ms; the streams take turns, sample by sample, so that a
// burst of load on the shared machine hits them alike; the median of
// `repeat` samples.
std::vector<double> replay_rates(const std::vector<const std::string*>& streams, int repeat,
                                 std::vector<std::uint64_t>& records)
{
    stream::ReplayerOptions ro;
    ro.undo = false;
    records.assign(streams.size(), 0);
    auto replay = [&](std::size_t i) {
        stream::Replayer r(*streams[i], "bench", ro);
        r.step_to(r.records_available());
        records[i] = r.position();
    };
    std::vector<int> runs(streams.size());
    for (std::size_t i = 0; i < streams.size(); ++i)
    {
        const double once = median_seconds(1, [&] { replay(i); });
        runs[i] = once >= 0.05 ? 1 : int(std::ceil(0.05 / std::max(once, 1e-6)));
    }
    std::vector<std::vector<double>> t(streams.size());
    for (int k = 0; k < repeat; ++k)
        for (std::size_t i = 0; i < streams.size(); ++i)
            t[i].push_back(median_seconds(1, [&] {
                for (int j = 0; j < runs[i]; ++j)
                    replay(i);
            }));
    std::vector<double> rates;
    for (std::size_t i = 0; i < streams.size(); ++i)
    {
        std::sort(t[i].begin(), t[i].end());
        rates.push_back(double(records[i]) * runs[i] / t[i][t[i].size() / 2]);
    }
    return rates;
}

void bench(const std::string& mesh_name, const IndexedMesh& in, const Options& opt, CollapsePlacement placement,
           const fs::path& tmp)
{
    const std::string name = mesh_name + (placement == CollapsePlacement::endpoint ? " (endpoint)"
                                          : placement == CollapsePlacement::hybrid ? " (hybrid)"
                                                                                   : " (plane)");
    HierarchyOptions o = bench_util::relative_hierarchy_options(in, 0.001, opt.levels);
    o.normalize.rounds = opt.rounds;
    o.coarse_rounds = opt.coarse_rounds;
    o.normalize.collapse.placement = placement;
    // One pass of the normalizer with level 0's options, as `meshres
    // normalize` runs it (the halfedge mesh built from the input included).
    NormalizeOptions pass = o.normalize;
    pass.resolution = o.resolution;
    pass.spread = o.spread;
    pass.max_shape_change = o.max_shape_change;
    const double t_pass = median_seconds(1, [&] {
        SurfaceMesh m = build_surface_mesh(in);
        normalize(m, pass);
    });
    Hierarchy h;
    const double t_build = median_seconds(1, [&] { h = build_hierarchy(in, o); });
    std::string lossless, q14;
    const double t_encode = median_seconds(1, [&] { lossless = stream::encode(h); });
    stream::WriteOptions wq;
    wq.quantize_bits = 14;
    const double t_encode_q = median_seconds(1, [&] { q14 = stream::encode(h, wq); });
    // The levels alone: the records end at level 0, the finest level.
    stream::WriteOptions wl = wq;
    wl.down_to_input = false;
    const std::string levels_q14 = stream::encode(h, wl);
    // Tile by tile (build --tile-vertices 4096): the same records in an order
    // that keeps replay in cache.
    stream::WriteOptions wt = wq;
    wt.tile_vertices = 4096;
    const std::string tiled_q14 = stream::encode(h, wt);
    // build --fast-replay: kept vertices by the mirror image, not equation 4, and right wings by offset.
    stream::WriteOptions wf = wq, wlf = wl;
    wf.kept_prediction = wlf.kept_prediction = stream::KeptPrediction::mirror;
    wf.right_wing_by_opposition = wlf.right_wing_by_opposition = false;
    const std::string fast_q14 = stream::encode(h, wf), levels_fast = stream::encode(h, wlf);
    const int repeat = in.n_faces() > 200000 ? std::min(opt.repeat, 3) : opt.repeat;
    std::vector<std::uint64_t> records;
    const std::vector<double> rates = replay_rates({&lossless, &q14, &tiled_q14, &fast_q14}, repeat, records);
    const double rate_lossless = rates[0], rate_q14 = rates[1], rate_tiled = rates[2], rate_fast = rates[3];
    const std::uint64_t records_q14 = records[1];

    // Extract level 0 from the file, next to reading it from binary PLY.
    const fs::path mrs = tmp / "s.mrs", ply = tmp / "level0.ply";
    {
        std::ofstream f(mrs, std::ios::binary);
        f.write(q14.data(), std::streamsize(q14.size()));
    }
    stream::ReplayerOptions ro;
    ro.undo = false;
    IndexedMesh level0;
    const double t_level0 = median_seconds(repeat, [&] {
        stream::Replayer r = stream::Replayer::open(mrs, ro);
        r.seek_level(0);
        level0 = r.extract();
    });
    write_mesh(ply, level0);
    const double t_ply = median_seconds(repeat, [&] {
        volatile std::size_t f = read_mesh(ply).n_faces();
        (void)f;
    });
    const long drc = draco_bytes(in, tmp);
    const long drc_level0 = draco_bytes(extract_level(h, 0), tmp);
    const double v = double(in.n_vertices());
    auto bits = [&](double bytes) { return 8.0 * bytes / v; };
    auto ratio = [](std::size_t a, long b) { return b > 0 ? double(a) / double(b) : -1.0; };
    std::printf("%-37s %8zu %3zu %7.3f %7.3f %9zu %7.1f %8zu %6.1f %8ld %6.1f %5.2f %8zu %8ld %5.2f %8llu %9.2e "
                "%9.2e %8zu %9.2e %8zu %5.2f %9.2e %8.4f %8.4f %7.3f %6.2f\n",
                name.c_str(), in.n_faces(), h.levels.size(), t_build, t_encode + t_encode_q, lossless.size(),
                bits(double(lossless.size())), q14.size(), bits(double(q14.size())), drc,
                drc > 0 ? bits(double(drc)) : -1.0, ratio(q14.size(), drc), levels_q14.size(), drc_level0,
                ratio(levels_q14.size(), drc_level0), (unsigned long long)records_q14, rate_lossless, rate_q14,
                tiled_q14.size(), rate_tiled, fast_q14.size(), ratio(levels_fast.size(), drc_level0), rate_fast,
                t_level0, t_ply, t_pass, (t_build + t_encode_q) / t_pass);
    std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv)
{
    std::string data = "../shared/data", samples = "samples";
    Options opt;
    std::size_t triangles = 1'000'000;
    std::string only; // measure only the meshes whose name contains this
    const char* usage = "usage: bench_stream [--data DIR] [--samples DIR] [--levels K] [--rounds R] "
                        "[--coarse-rounds R] [--placement plane|endpoint|hybrid|all] [--triangles N] [--repeat N] "
                        "[--only NAME]\n";
    for (int i = 1; i < argc; i += 2)
    {
        if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h"))
            return std::printf("%s", usage), 0;
        if (i + 1 == argc)
            return std::fprintf(stderr, "bench_stream: %s needs a value\n%s", argv[i], usage), 2;
        if (!std::strcmp(argv[i], "--data"))
            data = argv[i + 1];
        else if (!std::strcmp(argv[i], "--samples"))
            samples = argv[i + 1];
        else if (!std::strcmp(argv[i], "--levels"))
            opt.levels = unsigned(std::atoi(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--rounds"))
            opt.rounds = unsigned(std::atoi(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--coarse-rounds"))
            opt.coarse_rounds = unsigned(std::atoi(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--repeat"))
            opt.repeat = std::max(1, std::atoi(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--placement"))
        {
            if (!std::strcmp(argv[i + 1], "endpoint"))
                opt.placements = {CollapsePlacement::endpoint};
            else if (!std::strcmp(argv[i + 1], "plane"))
                opt.placements = {CollapsePlacement::plane_projection};
            else if (!std::strcmp(argv[i + 1], "hybrid"))
                opt.placements = {CollapsePlacement::hybrid};
            else if (std::strcmp(argv[i + 1], "all"))
            {
                std::fprintf(stderr, "bench_stream: --placement %s: expected plane, endpoint, hybrid or all\n",
                             argv[i + 1]);
                return 2;
            }
        }
        else if (!std::strcmp(argv[i], "--triangles"))
            triangles = std::strtoull(argv[i + 1], nullptr, 10);
        else if (!std::strcmp(argv[i], "--only"))
            only = argv[i + 1];
        else
            return std::fprintf(stderr, "bench_stream: unknown option %s\n%s", argv[i], usage), 2;
    }
    const int cpu = bench_util::pin_to_current_cpu();
    const fs::path tmp = fs::temp_directory_path() / ("meshres_bench_stream_" + std::to_string(::getpid()));
    fs::create_directories(tmp);
    std::printf("pinned to CPU %d (-1: not pinned); ", cpu);
    std::printf("levels %u, rounds %u (levels 1 and up %u); bits per finest (input) vertex; q14 = --quantize 14; "
                "draco = draco_encoder -qp 14 -cl 7 on the input; lev_q14_B = the 14-bit stream of the levels alone "
                "(--stop-at-level-0), "
                "drc_L0_B = Draco on level 0, the finest level; records (q14) and records/s of a full replay "
                "(stream::Replayer); q14t = --quantize 14 --tile-vertices 4096; q14f = --quantize 14 --fast-replay "
                "(its ratio: the levels alone to drc_L0_B); level0_s = open .mrs + replay to "
                "level 0; ply_s = read level 0 from binary PLY; pass_s = one normalize pass with level 0's options; "
                "build/pass = (build_s + the 14-bit encode) / pass_s\n",
                opt.levels, opt.rounds, opt.coarse_rounds);
    std::printf("%-37s %8s %3s %7s %7s %9s %7s %8s %6s %8s %6s %5s %8s %8s %5s %8s %9s %9s %8s %9s %8s %5s %9s %8s %8s %7s "
                "%6s\n",
                "mesh",
                "tris", "lev", "build_s", "enc_s", "lossless", "bits/v", "q14_B", "bits/v", "draco_B", "bits/v",
                "ratio", "lev_q14_B", "drc_L0_B", "ratio", "records", "rec/s", "rec/s q14", "q14t_B", "rec/s q14t",
                "q14f_B", "ratio", "rec/s q14f", "level0_s", "ply_s", "pass_s", "b/pass");
    std::vector<std::pair<std::string, fs::path>> meshes;
    std::set<std::string> seen;
    for (const char* n : {"femur", "fandisk", "cylinder_locally_refined", "elephant-with-holes", "three_peaks",
                          "blobby", "knot1", "camel", "anchor_dense"})
    {
        const fs::path p = fs::path(data) / (std::string(n) + ".off");
        if (fs::exists(p) && seen.insert(n).second)
            meshes.push_back({n, p});
    }
    if (fs::is_directory(samples))
    {
        std::vector<fs::path> files;
        for (const auto& e : fs::directory_iterator(samples))
            if (e.path().extension() == ".off")
                files.push_back(e.path());
        std::sort(files.begin(), files.end());
        for (const fs::path& p : files)
            if (seen.insert(p.stem().string()).second)
                meshes.push_back({"samples/" + p.stem().string(), p});
    }
    for (const auto& [name, path] : meshes)
    {
        if (name.find(only) == std::string::npos)
            continue;
        const IndexedMesh in = bench_util::read_repaired(path);
        for (const CollapsePlacement placement : opt.placements)
            bench(name, in, opt, placement, tmp);
    }
    if (triangles > 0 && std::string("generated sphere").find(only) != std::string::npos)
    {
        const IndexedMesh sphere = gen::make_sphere(gen::benchmark_sphere_options(triangles));
        for (const CollapsePlacement placement : opt.placements)
            bench("generated sphere", sphere, opt, placement, tmp);
    }
    fs::remove_all(tmp);
}
