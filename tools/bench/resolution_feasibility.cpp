// Copyright meshres developers. MIT licence.
// How much of a mesh can carry edges of length L0 within a distance C_MAX?
// An interpolating chord of length L on a surface of normal curvature k
// leaves a sagitta of about k L² / 8 (half that with balanced placement such
// as equation 4). This estimates k per edge from the angle between vertex
// normals and reports the fraction of edge length where the sagitta at L0
// exceeds C_MAX and 2·C_MAX: regions that must keep shorter edges, which
// pulls the median below L0 whatever the algorithm.
//
//   resolution_feasibility [--l0 2] [--cmax 0.001] MESH...
//   (L0 as a multiple of the input median, C_MAX as a fraction of the diagonal)

#include "core/io/mesh_io.h"
#include "tools/bench/bench_util.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/repair.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace meshres;

int main(int argc, char** argv)
{
    double l0_factor = 2.0, cmax_fraction = 0.001;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i)
    {
        if (!std::strcmp(argv[i], "--l0") && i + 1 < argc)
            l0_factor = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--cmax") && i + 1 < argc)
            cmax_fraction = std::atof(argv[++i]);
        else
            files.emplace_back(argv[i]);
    }
    if (files.empty())
    {
        std::fprintf(stderr, "usage: %s [--l0 F] [--cmax F] MESH...\n", argv[0]);
        return 2;
    }
    std::printf("%-32s %10s %10s %12s %12s\n", "mesh", "L0", "C_MAX", "sag>C_MAX", "sag>2C_MAX");
    for (const auto& f : files)
    {
        const IndexedMesh m = bench_util::read_repaired(f);
        const double l0 = l0_factor * edge_length_stats(m).median;
        const double cmax = cmax_fraction * bbox_diagonal(m);
        std::vector<Eigen::Vector3d> n(m.positions.size(), Eigen::Vector3d::Zero());
        for (const auto& t : m.triangles)
        {
            const Eigen::Vector3d a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
                                  c = m.positions[t[2]].cast<double>();
            const Eigen::Vector3d fn = (b - a).cross(c - a);
            for (int k = 0; k < 3; ++k)
                n[t[k]] += fn;
        }
        for (auto& x : n)
            x.normalize();
        double total = 0, over1 = 0, over2 = 0;
        for (const auto& [a, b] : unique_edges(m))
        {
            const double l = (m.positions[a] - m.positions[b]).cast<double>().norm();
            if (!(l > 0))
                continue;
            const double k = std::acos(std::clamp(n[a].dot(n[b]), -1.0, 1.0)) / l;
            const double sagitta = k * l0 * l0 / 8;
            total += l;
            over1 += sagitta > cmax ? l : 0;
            over2 += sagitta > 2 * cmax ? l : 0;
        }
        std::printf("%-32s %10.4g %10.4g %11.0f%% %11.0f%%\n", f.substr(f.find_last_of('/') + 1).c_str(), l0, cmax,
                    100 * over1 / total, 100 * over2 / total);
    }
}
