// Copyright meshres developers. MIT licence.
// Stream benchmark, per mesh: hierarchy build seconds next to one normalize
// pass, stream bytes and bits per input vertex (lossless), draco_encoder
// -qp 14 -cl 7 on the finest level (when the draco tools are installed),
// replay records per second (median of 5), and extract-to-level-0 time next
// to reading the same level from binary PLY.
//
//   bench_stream [--data DIR] [--levels K] [--triangles N]

#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "core/normalize/normalizer.h"
#include "core/repair.h"
#include "stream/stream.h"
#include "tools/generators/generators.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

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

long draco_bytes(const IndexedMesh& m, const fs::path& dir)
{
    const fs::path ply = dir / "draco_in.ply", drc = dir / "draco_out.drc";
    write_mesh(ply, m);
    const std::string cmd = "draco_encoder -i " + ply.string() + " -o " + drc.string() + " -qp 14 -cl 7 > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0 || !fs::exists(drc))
        return -1;
    return long(fs::file_size(drc));
}

void bench(const std::string& name, const IndexedMesh& in, unsigned levels, const fs::path& tmp)
{
    HierarchyOptions o;
    o.resolution = 2 * edge_length_stats(in).median;
    o.spread = 0.5 * o.resolution;
    o.max_shape_change = 0.001 * bbox_diagonal(in);
    o.max_levels = levels;
    o.measure_hausdorff = false;

    NormalizeOptions no = o.normalize;
    no.resolution = o.resolution;
    no.spread = o.spread;
    no.max_shape_change = o.max_shape_change;
    const double t_norm = median_seconds(1, [&] {
        SurfaceMesh m = build_surface_mesh(in);
        normalize(m, no);
    });
    Hierarchy h;
    const double t_build = median_seconds(1, [&] { h = build_hierarchy(in, o); });
    std::string bytes;
    const double t_encode = median_seconds(1, [&] { bytes = stream::encode(h); });
    const stream::Decoder full = [&] {
        stream::Decoder d;
        d.feed(bytes.data(), bytes.size());
        return d;
    }();
    const double t_replay = median_seconds(5, [&] {
        stream::Decoder d;
        d.feed(bytes.data(), bytes.size());
    });
    const double t_level0 = median_seconds(5, [&] {
        stream::Decoder d(0);
        d.feed(bytes.data(), bytes.size());
        volatile std::size_t f = d.mesh().n_faces();
        (void)f;
    });
    const IndexedMesh level0 = extract_level(h, 0);
    const fs::path ply = tmp / "level0.ply";
    write_mesh(ply, level0);
    const double t_ply = median_seconds(5, [&] {
        volatile std::size_t f = read_mesh(ply).n_faces();
        (void)f;
    });
    const long drc = draco_bytes(in, tmp);
    std::printf("%-26s %8zu %6zu %7.3f %7.3f %5.2f %9zu %7.1f %9ld %7.1f %10.2e %8.4f %8.4f\n", name.c_str(),
                in.n_faces(), h.levels.size(), t_norm, t_build + t_encode, (t_build + t_encode) / t_norm, bytes.size(),
                8.0 * double(bytes.size()) / double(in.n_vertices()), drc,
                drc > 0 ? 8.0 * double(drc) / double(in.n_vertices()) : -1.0,
                double(full.records_applied()) / t_replay, t_level0, t_ply);
    std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv)
{
    std::string data = "../shared/data";
    unsigned levels = 4;
    std::size_t triangles = 1'000'000;
    for (int i = 1; i + 1 < argc; i += 2)
    {
        if (!std::strcmp(argv[i], "--data"))
            data = argv[i + 1];
        else if (!std::strcmp(argv[i], "--levels"))
            levels = unsigned(std::atoi(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--triangles"))
            triangles = std::strtoull(argv[i + 1], nullptr, 10);
    }
    const fs::path tmp = fs::temp_directory_path() / "meshres_bench_stream";
    fs::create_directories(tmp);
    std::printf("%-26s %8s %6s %7s %7s %5s %9s %7s %9s %7s %10s %8s %8s\n", "mesh", "tris", "levels", "norm_s",
                "build_s", "ratio", "bytes", "bits/v", "draco_B", "d_bits/v", "records/s", "level0_s", "ply_s");
    for (const char* n : {"femur", "fandisk", "cylinder_locally_refined", "elephant-with-holes", "three_peaks", "camel"})
    {
        const fs::path p = fs::path(data) / (std::string(n) + ".off");
        if (!fs::exists(p))
            continue;
        IndexedMesh m = read_mesh(p);
        repair(m);
        bench(n, m, levels, tmp);
    }
    gen::SphereOptions so;
    so.bump_amplitude = 0.1f;
    so.unevenness = 3.0f;
    so.frequency = 1;
    while (20ull * so.frequency * so.frequency < triangles)
        ++so.frequency;
    bench("generated smooth sphere", gen::make_sphere(so), levels, tmp);
    fs::remove_all(tmp);
}
