// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Deterministic synthetic meshes standing in for the data of Johnson & Hebert
/// 1998, "Control of Polygonal Mesh Resolution for 3-D Computer Vision", §3–4:
///
/// | generator          | paper                         | topology                      |
/// |--------------------|-------------------------------|-------------------------------|
/// | make_cube          | polyhedral cube, Figs 9–10    | closed, genus 0               |
/// | make_blob          | Marching Cubes duck, Fig 11   | closed, genus 0 (see below)   |
/// | make_range_image   | range image with holes, Fig 13| open, several boundary loops  |
/// | make_terrain       | digital elevation map, Fig 14 | open disc, one boundary loop  |
/// | make_sphere        | (benchmarks)                  | closed, genus 0               |
///
/// Every generator is a pure function of its options: the same options give
/// bit-identical output. Randomness comes from an explicit `seed` through
/// SplitMix64 and only +, −, ×, ÷, sqrt and floor are applied to it (no libm
/// transcendental functions, no std::*_distribution), so the output is also
/// the same across compilers and standard libraries on IEEE 754 hardware
/// (checked: GCC 12 -O0/-O2 and Clang 14 -O3 agree bit for bit), barring
/// FMA contraction (e.g. -march with FMA plus -ffp-contract=fast). Triangles are counter-clockwise seen from outside (for the
/// open meshes: from the sensor / from above). No output has degenerate
/// (zero-area) faces or unreferenced vertices. Lengths are in model units.
///
/// All generators throw meshres::InvalidArgument for options out of the
/// documented range (NaN included) and for sizes whose output would exceed
/// `max_triangles`.

#include "core/indexed_mesh.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace meshres::gen {

/// Largest number of triangles (and of vertices) a generator will produce:
/// 3 × triangles indices must fit in a signed 32-bit integer.
inline constexpr std::uint64_t max_triangles = ((std::uint64_t{1} << 31) - 1) / 3;

// ---- cube ------------------------------------------------------------------

/// Options for make_cube().
struct CubeOptions
{
    /// Side length, > 0. The cube is [-size/2, size/2]³ (centred at the origin).
    float size = 1.0f;
    /// Grid quads per face edge, >= 1: 12·n² triangles, 6·n²+2 vertices.
    int n = 20;
    /// Space the grid lines unevenly (interval widths a seeded permutation of a
    /// linear ramp from 1 to `uneven_ratio`, per axis, hence consistent across
    /// creases) and pick each quad's diagonal at random — a stand-in for a CAD
    /// tessellation with widely varying edge lengths. Needs n >= 2 to show.
    bool uneven = false;
    /// With `uneven`: widest / narrowest grid interval, in [1, 1000].
    float uneven_ratio = 10.0f;
    std::uint64_t seed = 1;
};

/// A watertight cube whose faces are n×n quad grids split into triangles;
/// vertices on the 12 creases and 8 corners are shared between faces
/// (the polyhedral test object of the paper's Figs 9–10). Genus 0.
/// Even grid: every edge has length size/n or size·√2/n.
/// \throws InvalidArgument on options out of range or output too large.
IndexedMesh make_cube(const CubeOptions& options = {});

// ---- blob (marching-cubes-like data) ---------------------------------------

/// Options for make_blob().
struct BlobOptions
{
    /// Edge of the sampling box [-size/2, size/2]³, > 0. The surface stays
    /// within 85 % of it.
    float size = 1.0f;
    /// Grid cells per axis, in [4, 2048]. Output grows as resolution²
    /// (about 10.8·resolution² triangles with the default seed and bumps,
    /// varying with the seed; 305 gives 1.0 M, 609 gives 4.0 M).
    int resolution = 64;
    /// Seeded bumps and dents on a seeded ellipsoid, in [0, 20]. (More make
    /// thin spikes that only fine grids resolve.)
    int bumps = 6;
    std::uint64_t seed = 1;
};

/// The iso-surface of a star-shaped implicit function (a seeded ellipsoid with
/// smooth radial bumps and dents), polygonised on a regular grid with Marching
/// Tetrahedra — each cube split into the 6 Kuhn tetrahedra around its main
/// diagonal, which neighbouring cells agree on, so the surface is provably
/// watertight and 2-manifold. Like Marching Cubes output (the paper's Fig 11)
/// it is full of very short edges and slivers. Vertices are placed on grid
/// edges with the interpolation parameter clamped to [0.01, 0.99] so no face
/// is degenerate (shape error below 1 % of a cell). Always closed and
/// 2-manifold. The continuous surface is star-shaped, hence one component of
/// genus 0. The polygonisation had that topology in every case we tried at
/// resolution >= 10 (2 500 combinations: resolution 10–48, 50 seeds, 0–20
/// bumps) and at resolution 8–9 with the default bumps (600 seeds); coarser
/// grids can pinch off or bridge thin bumps.
/// \throws InvalidArgument on options out of range or output too large.
IndexedMesh make_blob(const BlobOptions& options = {});

// ---- range image -----------------------------------------------------------

/// Options for make_range_image().
struct RangeImageOptions
{
    /// Image size in pixels, each >= 2; (width·height) <= max_triangles / 2.
    int width = 320;
    int height = 240;
    /// A triangle is dropped as spanning a range discontinuity when one of its
    /// edges is longer than this × the median 3-D distance between
    /// 4-neighbour pixels. In (1, 1000].
    float discontinuity_factor = 4.0f;
    /// Number of disc-shaped dropouts (specular reflections), in [0, 1000];
    /// placed at seeded spots, apart from each other and from the image
    /// border (fewer when the image is too small to fit them).
    int holes = 4;
    /// Mean dropout radius as a fraction of min(width, height), in [0, 0.25].
    float hole_radius = 0.04f;
    /// Uniform range noise amplitude, in pixel pitches, in [0, 1].
    float noise = 0.0f;
    /// Drives the dropouts and the noise; the scene itself is fixed.
    std::uint64_t seed = 1;
};

/// A simulated orthographic range sensor looking 37° down at a floor with a
/// box, a cylinder and a sphere on it (the paper's Fig 13). Each pixel with a
/// return becomes a vertex at its 3-D hit point, in world coordinates (y up,
/// floor y = 0, scene roughly 3.2 units wide whatever the resolution); each
/// pixel quad gives two triangles (fixed diagonal), kept only if its pixels
/// have returns and no edge crosses a range discontinuity; seeded disc-shaped
/// regions have no return. Then, to make the result 2-manifold, every vertex
/// whose remaining triangles form several fans keeps only its largest fan
/// (repeated until no such vertex is left; a bow-tie costs a few triangles
/// rather than duplicating vertices). Unreferenced vertices are dropped.
/// The result has several boundary loops (image border, holes, occlusion
/// slits) and may have a few small components.
/// \throws InvalidArgument on options out of range or output too large.
IndexedMesh make_range_image(const RangeImageOptions& options = {});

// ---- terrain ---------------------------------------------------------------

/// Options for make_terrain().
struct TerrainOptions
{
    /// Vertices per side, >= 2: 2·(size−1)² triangles, size² vertices.
    int size = 257;
    /// Side of the square footprint [-extent/2, extent/2]² in the xy plane, > 0.
    float extent = 1.0f;
    /// Height range (max − min z) as a fraction of extent, in [0, 10].
    float height = 0.15f;
    /// Per-octave amplitude gain of the fBm, = 2^−H for Hurst exponent H;
    /// in (0, 1). Larger is rougher.
    float roughness = 0.5f;
    /// Amplitude of one long curved ridge relative to the fractal, in [0, 10];
    /// 0 disables it.
    float ridge = 1.0f;
    std::uint64_t seed = 1;
};

/// A digital elevation map (the paper's Fig 14): a regular grid of heights
/// z(x, y) from fBm of seeded value noise (octaves down to two grid cells)
/// plus a prominent sharp-crested ridge, then shifted so min z = 0.
/// Each grid quad gives two triangles (fixed diagonal), CCW seen from +z.
/// One component, one boundary loop, Euler characteristic 1.
/// \throws InvalidArgument on options out of range or output too large.
IndexedMesh make_terrain(const TerrainOptions& options = {});

// ---- sphere ----------------------------------------------------------------

/// Options for make_sphere().
struct SphereOptions
{
    /// Base radius, > 0. Centred at the origin.
    float radius = 1.0f;
    /// Subdivisions of each icosahedron edge, >= 1: 20·f² triangles,
    /// 10·f²+2 vertices (f = 224 gives 1 003 520 triangles).
    int frequency = 32;
    /// Height of the smooth low-frequency bumps relative to radius, in [0, 0.5]
    /// (the surface radius stays within radius·(1 ± bump_amplitude)).
    float bump_amplitude = 0.0f;
    /// Number of seeded bumps, in [0, 64].
    int bumps = 5;
    /// Ratio between the edge lengths of the coarsest and of the finest region
    /// (a smooth reparametrisation of the sphere pulling vertices towards a
    /// seeded pole); 1 gives the usual geodesic sphere. In [1, 100].
    float unevenness = 1.0f;
    std::uint64_t seed = 1;
};

/// A geodesic sphere: the icosahedron with every face split into f² triangles,
/// projected onto the sphere, optionally reparametrised (`unevenness`) and
/// displaced radially (`bump_amplitude`). Every vertex p lies on the analytic
/// surface |p| = sphere_surface_radius(options, p) up to float rounding.
/// Closed, genus 0 (the surface is star-shaped about the origin).
/// \throws InvalidArgument on options out of range or output too large.
IndexedMesh make_sphere(const SphereOptions& options = {});

/// The benchmarks' large mesh (bench_normalize, bench_stream): bumps of 0.1,
/// edges 3:1 from pole to pole, and the smallest frequency that gives at
/// least `triangles` triangles (20·f²).
SphereOptions benchmark_sphere_options(std::size_t triangles);

/// The analytic radius of make_sphere(options) in `direction` (need not be
/// unit, must be non-zero).
/// \throws InvalidArgument on options out of range.
float sphere_surface_radius(const SphereOptions& options, const Eigen::Vector3f& direction);

// ---- CLI dispatcher --------------------------------------------------------

/// The kinds accepted by make_sample(): "cube", "blob", "range", "terrain", "sphere".
std::vector<std::string> sample_kinds();

/// A representative mesh of `kind` with roughly `approx_triangles` (T)
/// triangles — within a factor 1.5 for T >= 1000; smaller requests get the
/// generator's minimum size. Used by `meshres sample KIND`. Sizing:
/// - "cube":    uneven cube, n = round(√(T/12));
/// - "blob":    default blob, resolution from a pilot run at resolution 24
///              scaled by √(T / pilot triangles), clamped to [8, 2048];
/// - "range":   default scene, 4:3 image of width round(√(T/(2·0.92)·4/3))
///              (about 8 % of the pixel triangles are removed);
/// - "terrain": size = round(√(T/2)) + 1;
/// - "sphere":  frequency = round(√(T/20)), bump_amplitude 0.1, unevenness 4.
/// `seed` is passed to the generator.
/// \throws InvalidArgument for an unknown kind (the message lists the valid
///         ones) or approx_triangles outside [1, max_triangles].
IndexedMesh make_sample(std::string_view kind, std::size_t approx_triangles, std::uint64_t seed = 1);

} // namespace meshres::gen
