// Copyright meshres developers. MIT licence.
#include "core/geometry/vertex_normals.h"

#include "core/error.h"

#include <Eigen/Geometry>

#include <cmath>
#include <string>

namespace meshres {

std::vector<Eigen::Vector3f> area_weighted_normals(const IndexedMesh& mesh)
{
    const std::size_t n = mesh.n_vertices();
    std::vector<Eigen::Vector3d> sum(n, Eigen::Vector3d::Zero());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const Triangle& t = mesh.triangles[f];
        if (t[0] >= n || t[1] >= n || t[2] >= n)
            throw InvalidArgument("area_weighted_normals: triangle " + std::to_string(f) +
                                  " references a vertex out of range");
        const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
        const Eigen::Vector3d b = mesh.positions[t[1]].cast<double>();
        const Eigen::Vector3d c = mesh.positions[t[2]].cast<double>();
        // |cross| is twice the area: the weighting is by area.
        const Eigen::Vector3d w = (b - a).cross(c - a);
        for (const std::uint32_t v : t)
            sum[v] += w;
    }
    std::vector<Eigen::Vector3f> out(n);
    for (std::size_t v = 0; v < n; ++v) {
        const double len = sum[v].norm();
        if (len > 0 && std::isfinite(len)) {
            out[v] = (sum[v] / len).cast<float>();
            // Renormalize in float so the stored vector is unit to float precision.
            out[v] /= out[v].norm();
        } else {
            out[v] = Eigen::Vector3f::UnitZ();
        }
    }
    return out;
}

} // namespace meshres
