// Tests for core/io: readers (every variant and every bad-input case),
// writers (bit-exact round trips) and atomic replacement.

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/mesh_io.h"
#include "core/repair.h"
#include "allocation_watch.h"
#include "test_data.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace meshres;

namespace {

void write_bytes(const fs::path& p, std::string_view bytes)
{
    std::ofstream out(p, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(out.good());
}

std::string read_bytes(const fs::path& p)
{
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// Reads `p`, which must fail with an InputError naming the file, containing
/// `hint` and, when `line` > 0, "(line N)".
void check_read_error(const fs::path& p, const std::string& hint, long line = 0, const ReadOptions& options = {})
{
    std::string message = "no exception";
    try {
        (void)read_mesh(p, options);
    } catch (const InputError& e) {
        message = e.what();
        CHECK(e.file() == p.string());
        if (line > 0)
            CHECK(e.line() == line);
    } catch (const std::exception& e) {
        message = std::string("wrong exception type: ") + e.what();
    }
    INFO("message: ", message);
    CHECK(contains(message, p.string()));
    CHECK(contains(message, hint));
    if (line > 0)
        CHECK(contains(message, "(line " + std::to_string(line) + ")"));
}

/// Writes `text` to DIR/name and checks that reading it fails as above.
void check_bad_file(const fs::path& dir, const std::string& name, std::string_view text, const std::string& hint,
                    long line = 0)
{
    const fs::path p = dir / name;
    write_bytes(p, text);
    INFO("file: ", name);
    check_read_error(p, hint, line);
}

bool same_bits(const Eigen::Vector3f& a, const Eigen::Vector3f& b)
{
    for (int i = 0; i < 3; ++i)
        if (std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i]))
            return false;
    return true;
}

void check_identical(const IndexedMesh& a, const IndexedMesh& b)
{
    REQUIRE(a.positions.size() == b.positions.size());
    for (std::size_t i = 0; i < a.positions.size(); ++i) {
        CAPTURE(i);
        CHECK(a.positions[i] == b.positions[i]);
        CHECK(same_bits(a.positions[i], b.positions[i])); // also tells -0 from +0
    }
    CHECK(a.triangles == b.triangles);
}

/// A tetrahedron-ish mesh with floats that are hard to print and parse.
IndexedMesh awkward_mesh()
{
    IndexedMesh m;
    m.positions = {
        {1e-30f, 123456.789f, -0.0f},
        {0.1f, -3.4028235e38f, std::numeric_limits<float>::min()},
        {std::numeric_limits<float>::denorm_min(), 0.3f, 7.0f},
        {-1.5f, 2.5e7f, 1.0f / 3.0f},
        {16777217.0f, -1e-7f, 0.0f},
        {3.14159274f, 2.71828183f, -123.456e-20f},
    };
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 3, 2}, {0, 3, 1}, {4, 5, 0}, {5, 4, 3}};
    return m;
}

IndexedMesh unit_cube()
{
    IndexedMesh m;
    for (int i = 0; i < 8; ++i)
        m.positions.emplace_back(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1));
    m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    return m;
}

// Writing a cube to `p` fails with an OutputError naming `p` and `hint`.
void check_write_error(const fs::path& p, const std::string& hint)
{
    INFO("file: ", p.string());
    try {
        write_mesh(p, unit_cube());
        FAIL("expected OutputError");
    } catch (const OutputError& e) {
        CHECK(contains(e.what(), p.string()));
        CHECK(contains(e.what(), hint));
    }
}

/// Little helper to assemble binary files in either byte order.
struct Bytes
{
    std::string s;
    bool big = false;
    template <class T>
    Bytes& put(T v)
    {
        char b[sizeof(T)];
        std::memcpy(b, &v, sizeof(T));
        if (big != (std::endian::native == std::endian::big))
            std::reverse(b, b + sizeof(T));
        s.append(b, sizeof(T));
        return *this;
    }
    Bytes& text(std::string_view t)
    {
        s.append(t);
        return *this;
    }
};

std::string stl_ascii(const IndexedMesh& m)
{
    std::ostringstream s;
    s.precision(9);
    s << "solid cube\n";
    for (const auto& t : m.triangles) {
        s << "  facet normal 0 0 0\n    outer loop\n";
        for (auto v : t)
            s << "      vertex " << m.positions[v].x() << " " << m.positions[v].y() << " " << m.positions[v].z()
              << "\n";
        s << "    endloop\n  endfacet\n";
    }
    s << "endsolid cube\n";
    return s.str();
}

std::string stl_binary(const IndexedMesh& m, std::string_view header = "binary stl")
{
    Bytes b;
    std::string h(header);
    h.resize(80, ' ');
    b.text(h).put(static_cast<std::uint32_t>(m.triangles.size()));
    for (const auto& t : m.triangles) {
        b.put(0.f).put(0.f).put(0.f);
        for (auto v : t)
            b.put(m.positions[v].x()).put(m.positions[v].y()).put(m.positions[v].z());
        b.put(std::uint16_t{0});
    }
    return b.s;
}

std::string ply_binary_header(const char* format, std::uint64_t nv, std::uint64_t nf)
{
    return std::string("ply\nformat ") + format + " 1.0\nelement vertex " + std::to_string(nv) +
           "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(nf) +
           "\nproperty list uchar int vertex_indices\nend_header\n";
}

} // namespace

TEST_SUITE("io")
{
    TEST_CASE("writers round-trip bit-exactly through their readers")
    {
        const fs::path dir = test::scratch_dir("io_roundtrip");
        const IndexedMesh m = awkward_mesh();
        for (const char* name : {"m.obj", "m.off", "m.ply"}) {
            CAPTURE(name);
            write_mesh(dir / name, m);
            check_identical(read_mesh(dir / name), m);
        }
        WriteOptions ascii;
        ascii.ply_ascii = true;
        write_mesh(dir / "ascii.ply", m, ascii);
        CHECK(contains(read_bytes(dir / "ascii.ply"), "format ascii 1.0"));
        check_identical(read_mesh(dir / "ascii.ply"), m);
        CHECK(contains(read_bytes(dir / "m.ply"), "format binary_little_endian 1.0"));
        CHECK(contains(read_bytes(dir / "m.ply"), "property list uchar int vertex_indices"));
        fs::remove_all(dir);
    }

    TEST_CASE("text writers use the shortest round-trip form of each float")
    {
        const fs::path dir = test::scratch_dir("io_shortest");
        IndexedMesh m;
        m.positions = {{0.1f, -0.0f, 1e-30f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}};
        m.triangles = {{0, 1, 2}};
        write_mesh(dir / "s.obj", m);
        CHECK(contains(read_bytes(dir / "s.obj"), "v 0.1 -0 1e-30\n"));
        CHECK(contains(read_bytes(dir / "s.obj"), "f 1 2 3\n"));
        fs::remove_all(dir);
    }

    TEST_CASE("the extension is case-insensitive")
    {
        const fs::path dir = test::scratch_dir("io_case");
        write_mesh(dir / "CUBE.OBJ", unit_cube());
        CHECK(read_mesh(dir / "CUBE.OBJ").n_faces() == 12);
        write_mesh(dir / "Cube.Ply", unit_cube());
        CHECK(read_mesh(dir / "Cube.Ply").n_faces() == 12);
        CHECK(format_from_extension("a.StL") == MeshFormat::stl);
        CHECK(format_from_extension("a.off.gz") == std::nullopt);
        fs::remove_all(dir);
    }

    TEST_CASE("OBJ: quads, v/vt/vn, negative indices, comments and other statements")
    {
        const fs::path dir = test::scratch_dir("io_obj");
        write_bytes(dir / "a.obj", "# a comment\n"
                                   "mtllib x.mtl\n"
                                   "o thing\n"
                                   "v 0 0 0\n"
                                   "v 1 0 0 # trailing comment\n"
                                   "v 1 1 0 1.0\n"   // w ignored
                                   "v 0 1 0 0.5 0.5 0.5\n" // colour ignored
                                   "vt 0 0\nvn 0 0 1\n"
                                   "g group\nusemtl m\ns off\n"
                                   "f 1/1/1 2/1/1 3/1/1 4/1/1\n" // quad -> 2 triangles
                                   "v 0 0 1\r\n"                 // CRLF
                                   "f -1 -4 -3\r\n"              // relative to 5 vertices so far
                                   "f 1//1 2//1 5//1\n"
                                   "f 1/1 +3 5\n"
                                   "l 1 2\n");
        const IndexedMesh m = read_mesh(dir / "a.obj");
        REQUIRE(m.n_vertices() == 5);
        CHECK(m.positions[2] == Eigen::Vector3f(1, 1, 0));
        CHECK(m.positions[4] == Eigen::Vector3f(0, 0, 1));
        const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {4, 1, 2}, {0, 1, 4}, {0, 2, 4}};
        CHECK(m.triangles == expected);

        // A pentagon is fanned from its first vertex.
        write_bytes(dir / "p.obj", "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\n");
        const std::vector<Triangle> fan = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
        CHECK(read_mesh(dir / "p.obj").triangles == fan);

        // Forward references are accepted when the vertex does appear later.
        write_bytes(dir / "fwd.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
        CHECK(read_mesh(dir / "fwd.obj").n_faces() == 1);
        fs::remove_all(dir);
    }

    TEST_CASE("OFF: comments, counts on the header line, NOFF/COFF extras, face colours")
    {
        const fs::path dir = test::scratch_dir("io_off");
        write_bytes(dir / "a.off", "# leading comment\n"
                                   "OFF\n"
                                   "\n"
                                   "# counts follow\n"
                                   "4 2 0\n"
                                   "0 0 0\n"
                                   "1 0 0 # comment after a vertex\n"
                                   "# a comment line between vertices\n"
                                   "1 1 0\n"
                                   "0 1 0\n"
                                   "3 0 1 2\n"
                                   "3 0 2 3 255 0 0\n"); // face colour ignored
        IndexedMesh m = read_mesh(dir / "a.off");
        CHECK(m.n_vertices() == 4);
        const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}};
        CHECK(m.triangles == expected);

        write_bytes(dir / "n.off", "NOFF\n4 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n");
        m = read_mesh(dir / "n.off");
        CHECK(m.positions[1] == Eigen::Vector3f(1, 0, 0));
        CHECK(m.triangles == expected);

        write_bytes(dir / "c.off", "COFF 3 1 0\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n");
        m = read_mesh(dir / "c.off");
        CHECK(m.positions[2] == Eigen::Vector3f(0, 1, 0));
        CHECK(m.n_faces() == 1);

        write_bytes(dir / "cn.off", "CNOFF\n3 1\n0 0 0 0 0 1 1 0 0 1\n1 0 0 0 0 1 1 0 0 1\n0 1 0 0 0 1 1 0 0 1\n3 0 1 2");
        CHECK(read_mesh(dir / "cn.off").n_faces() == 1); // no final newline, no edge count
        fs::remove_all(dir);
    }

    TEST_CASE("PLY ascii: double coordinates, extra properties and elements")
    {
        const fs::path dir = test::scratch_dir("io_ply_ascii");
        write_bytes(dir / "a.ply", "ply\r\n"
                                   "format ascii 1.0\r\n"
                                   "comment made by hand\r\n"
                                   "obj_info nothing\r\n"
                                   "element vertex 4\r\n"
                                   "property double x\r\n"
                                   "property double y\r\n"
                                   "property float nx\r\n"
                                   "property double z\r\n"
                                   "property uchar red\r\n"
                                   "property list uchar float extra\r\n"
                                   "element face 2\r\n"
                                   "property uchar flags\r\n"
                                   "property list uchar int vertex_indices\r\n"
                                   "property list uchar float texcoord\r\n"
                                   "element edge 1\r\n"
                                   "property int vertex1\r\n"
                                   "property int vertex2\r\n"
                                   "end_header\r\n"
                                   "0.5 0 9 0 255 0\r\n"
                                   "1 0 9 0 255 2 0.5 0.5\r\n"
                                   "1 1 9 0 255 1 7\r\n"
                                   "0 1 9 0.25 255 0\r\n"
                                   "1 4 0 1 2 3 0\r\n"
                                   "0 3 2 1 0 6 0 0 1 0 1 1\r\n"
                                   "0 1\r\n");
        const IndexedMesh m = read_mesh(dir / "a.ply");
        REQUIRE(m.n_vertices() == 4);
        CHECK(m.positions[0] == Eigen::Vector3f(0.5f, 0, 0));
        CHECK(m.positions[3] == Eigen::Vector3f(0, 1, 0.25f));
        const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {2, 1, 0}};
        CHECK(m.triangles == expected);
        fs::remove_all(dir);
    }

    TEST_CASE("PLY binary: little and big endian, double coordinates, int counts, skipped elements")
    {
        const fs::path dir = test::scratch_dir("io_ply_binary");
        for (const bool big : {false, true}) {
            CAPTURE(big);
            Bytes b;
            b.big = big;
            b.text(std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                   " 1.0\n"
                   "element material 2\n"
                   "property uchar r\n"
                   "property list ushort short names\n"
                   "element vertex 4\n"
                   "property short flags\n"
                   "property double x\n"
                   "property double y\n"
                   "property double z\n"
                   "property float confidence\n"
                   "element face 2\n"
                   "property int id\n"
                   "property list int uint vertex_index\n"
                   "end_header\n");
            b.put(std::uint8_t{1}).put(std::uint16_t{2}).put(std::int16_t{-1}).put(std::int16_t{7});
            b.put(std::uint8_t{2}).put(std::uint16_t{0});
            const double xyz[4][3] = {{0.125, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 1e-3}};
            for (const auto& p : xyz)
                b.put(std::int16_t{3}).put(p[0]).put(p[1]).put(p[2]).put(0.5f);
            b.put(std::int32_t{10}).put(std::int32_t{3}).put(0u).put(1u).put(2u);
            b.put(std::int32_t{11}).put(std::int32_t{4}).put(0u).put(1u).put(2u).put(3u);
            const fs::path p = dir / (big ? "big.ply" : "little.ply");
            write_bytes(p, b.s);
            const IndexedMesh m = read_mesh(p);
            REQUIRE(m.n_vertices() == 4);
            CHECK(m.positions[0] == Eigen::Vector3f(0.125f, 0, 0));
            CHECK(m.positions[3] == Eigen::Vector3f(0, 1, static_cast<float>(1e-3)));
            const std::vector<Triangle> expected = {{0, 1, 2}, {0, 1, 2}, {0, 2, 3}};
            CHECK(m.triangles == expected);
        }
        fs::remove_all(dir);
    }

    TEST_CASE("STL ascii and binary are welded; binary is detected by size, not 'solid'")
    {
        const fs::path dir = test::scratch_dir("io_stl");
        const IndexedMesh cube = unit_cube();
        write_bytes(dir / "a.stl", stl_ascii(cube));
        write_bytes(dir / "b.stl", stl_binary(cube));
        write_bytes(dir / "solid_header.stl", stl_binary(cube, "solid but actually binary"));
        for (const char* name : {"a.stl", "b.stl", "solid_header.stl"}) {
            CAPTURE(name);
            const IndexedMesh m = read_mesh(dir / name);
            CHECK(m.n_vertices() == 8);
            REQUIRE(m.n_faces() == 12);
            // Same geometry, face by face.
            for (std::size_t f = 0; f < 12; ++f)
                for (int k = 0; k < 3; ++k)
                    CHECK(m.positions[m.triangles[f][k]] == cube.positions[cube.triangles[f][k]]);
            // First occurrence keeps its index: the first face is 0 1 2.
            CHECK(m.triangles[0] == Triangle{0, 1, 2});
        }
        fs::remove_all(dir);
    }

    TEST_CASE("weld_exact merges equal positions deterministically, -0 == +0")
    {
        IndexedMesh m;
        m.positions = {{0, 0, 0}, {1, 0, 0}, {-0.0f, 0, 0}, {0, 1, 0}, {1, 0, 0}};
        m.triangles = {{0, 1, 3}, {2, 4, 3}};
        weld_exact(m);
        REQUIRE(m.n_vertices() == 3);
        CHECK(same_bits(m.positions[0], Eigen::Vector3f(0, 0, 0))); // the first occurrence's bits
        CHECK(m.positions[1] == Eigen::Vector3f(1, 0, 0));
        CHECK(m.positions[2] == Eigen::Vector3f(0, 1, 0));
        const std::vector<Triangle> expected = {{0, 1, 2}, {0, 1, 2}};
        CHECK(m.triangles == expected);

        IndexedMesh clean = unit_cube();
        weld_exact(clean);
        check_identical(clean, unit_cube());

        const fs::path dir = test::scratch_dir("io_weld");
        write_bytes(dir / "dup.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nf 3 4 5\n");
        CHECK(read_mesh(dir / "dup.obj").n_vertices() == 5);
        ReadOptions weld;
        weld.weld = true;
        const IndexedMesh w = read_mesh(dir / "dup.obj", weld);
        CHECK(w.n_vertices() == 4);
        CHECK(w.triangles[1] == Triangle{2, 1, 3});
        fs::remove_all(dir);
    }

    // ---- bad input ----------------------------------------------------------

    TEST_CASE("bad input: missing file, directory, empty file, unknown extension")
    {
        const fs::path dir = test::scratch_dir("io_bad_fs");
        check_read_error(dir / "missing.obj", "cannot open: No such file or directory");
        fs::create_directory(dir / "folder.obj");
        check_read_error(dir / "folder.obj", "is a directory");
        for (const char* name : {"empty.obj", "empty.off", "empty.ply", "empty.stl"})
            check_bad_file(dir, name, "", "file is empty");
        check_bad_file(dir, "mesh.xyz", "v 0 0 0\n", "unknown mesh file extension '.xyz'");
        check_bad_file(dir, "noextension", "v 0 0 0\n", "has no file extension");
        ReadOptions tiny;
        tiny.max_file_bytes = 4;
        write_bytes(dir / "big.obj", "v 0 0 0\n");
        check_read_error(dir / "big.obj", "more than the limit", 0, tiny);
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: garbage bytes in every format")
    {
        const fs::path dir = test::scratch_dir("io_bad_garbage");
        std::mt19937 rng(42);
        std::string garbage = "\x89\x01\xff";
        garbage.push_back('\0');
        for (int i = 0; i < 4000; ++i)
            garbage.push_back(static_cast<char>(rng() & 0xff));
        check_bad_file(dir, "g.obj", garbage, "not an OBJ statement", 1);
        check_bad_file(dir, "g.off", garbage, "not an OFF file", 1);
        check_bad_file(dir, "g.ply", garbage, "not a PLY file", 1);
        check_bad_file(dir, "g.stl", garbage, "binary STL header claims");
        check_bad_file(dir, "short.stl", "\x01\x02garbage", "not an STL file");
        check_bad_file(dir, "text.off", "hello world\n", "not an OFF file: expected 'OFF' header, found 'hello'", 1);
        // Random garbage appended to valid headers must not crash either.
        for (int trial = 0; trial < 50; ++trial) {
            std::string tail;
            for (int i = 0; i < 200; ++i)
                tail.push_back(static_cast<char>(rng() & 0xff));
            for (const char* head : {"OFF\n3 1 0\n", "ply\nformat binary_little_endian 1.0\nelement vertex 3\n",
                                     "v 0 0 0\nf ", "solid x\nfacet normal "}) {
                const std::string ext = head[0] == 'O' ? ".off" : head[0] == 'p' ? ".ply" : head[0] == 'v' ? ".obj" : ".stl";
                const fs::path p = dir / ("t" + ext);
                write_bytes(p, std::string(head) + tail);
                CHECK_THROWS_AS((void)read_mesh(p), InputError);
            }
        }
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: truncated files")
    {
        const fs::path dir = test::scratch_dir("io_bad_truncated");
        // Enough bytes for the counts check, but the last face is missing.
        check_bad_file(dir, "t.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n# padding padding\n",
                       "expected 2 faces, found 1", 8);
        check_bad_file(dir, "counts.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n", "header claims 4 vertices and 2 faces", 2);
        check_bad_file(dir, "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2", "face with 2 vertices", 4);
        check_bad_file(dir, "vertex.obj", "v 0 0 0\nv 1 0", "vertex needs 3 coordinates", 2);

        std::string ply = ply_binary_header("binary_little_endian", 3, 1);
        Bytes body;
        body.put(0.f).put(0.f).put(0.f).put(1.f).put(0.f).put(0.f).put(0.f).put(1.f).put(0.f);
        body.put(std::uint8_t{3}).put(0).put(1).put(2);
        const fs::path ok = dir / "full.ply";
        write_bytes(ok, ply + body.s);
        CHECK(read_mesh(ok).n_faces() == 1);
        check_bad_file(dir, "t.ply", ply + body.s.substr(0, body.s.size() - 3), "truncated file");
        check_bad_file(dir, "header.ply", ply.substr(0, ply.size() - 12), "no end_header");
        check_bad_file(dir, "t_ascii.ply",
                       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                       "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
                       "unexpected end of file in 'face'", 13);

        const std::string stl = stl_binary(unit_cube());
        check_bad_file(dir, "t.stl", stl.substr(0, stl.size() - 1), "binary STL header claims 12 triangles");
        const std::string ascii = stl_ascii(unit_cube());
        check_bad_file(dir, "ta.stl", ascii.substr(0, ascii.find("endfacet")), "unexpected end of file", 8);
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: out-of-range, zero and negative indices")
    {
        const fs::path dir = test::scratch_dir("io_bad_index");
        const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        check_bad_file(dir, "range.obj", v3 + "f 1 2 3\nf 1 2 9\n", "vertex index 9 is out of range", 5);
        check_bad_file(dir, "zero.obj", v3 + "\nf 0 1 2\n", "vertex index 0 in face (OBJ indices start at 1)", 5);
        check_bad_file(dir, "negative.obj", v3 + "f -4 1 2\n", "relative vertex index -4 refers before the first vertex", 4);
        check_bad_file(dir, "huge.obj", v3 + "f 1 2 99999999999999999999\n", "invalid face vertex", 4);
        check_bad_file(dir, "slash.obj", v3 + "f 1 2 x/1\n", "invalid face vertex 'x/1'", 4);

        const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
        check_bad_file(dir, "range.off", off + "3 0 1 3\n", "vertex index 3 out of range", 6);
        check_bad_file(dir, "neg.off", off + "3 0 -1 2\n", "vertex index -1 out of range", 6);

        const std::string ascii_head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                       "end_header\n0 0 0\n1 0 0\n0 1 0\n";
        check_bad_file(dir, "range_ascii.ply", ascii_head + "3 0 1 5\n", "vertex index 5 out of range", 13);
        Bytes b;
        b.text(ply_binary_header("binary_little_endian", 3, 1));
        b.put(0.f).put(0.f).put(0.f).put(1.f).put(0.f).put(0.f).put(0.f).put(1.f).put(0.f);
        b.put(std::uint8_t{3}).put(0).put(-2).put(2);
        check_bad_file(dir, "range.ply", b.s, "face 0: vertex index -2 out of range");
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: NaN, inf and overflowing coordinates")
    {
        const fs::path dir = test::scratch_dir("io_bad_float");
        const std::string f = "f 1 2 3\n";
        check_bad_file(dir, "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\n" + f, "non-finite coordinate 'nan'", 2);
        check_bad_file(dir, "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 -inf 0\n" + f, "non-finite coordinate '-inf'", 3);
        check_bad_file(dir, "big.obj", "v 1e999 0 0\nv 1 0 0\nv 0 1 0\n" + f, "coordinate '1e999' is out of float range", 1);
        check_bad_file(dir, "big2.obj", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\n" + f, "out of float range", 1);
        check_bad_file(dir, "word.obj", "v 1 zero 0\nv 1 0 0\nv 0 1 0\n" + f, "invalid number 'zero'", 1);
        check_bad_file(dir, "inf.off", "OFF\n3 1 0\n0 0 0\n1 infinity 0\n0 1 0\n3 0 1 2\n", "non-finite coordinate", 4);
        check_bad_file(dir, "big.off", "OFF\n3 1 0\n0 0 0\n1 0 -1e999\n0 1 0\n3 0 1 2\n", "out of float range", 4);

        // Tiny values underflow quietly to a subnormal or zero: not an error.
        const fs::path tiny = dir / "tiny.obj";
        write_bytes(tiny, "v 1e-50 0 0\nv 1e-40 0 0\nv 0 1 0\n" + f);
        const IndexedMesh m = read_mesh(tiny);
        CHECK(m.positions[0].x() == 0.0f);
        CHECK(m.positions[1].x() > 0.0f);

        Bytes b;
        b.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
               "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
        b.put(0.0).put(0.0).put(0.0).put(1e300).put(0.0).put(0.0).put(0.0).put(1.0).put(0.0);
        b.put(std::uint8_t{3}).put(0).put(1).put(2);
        check_bad_file(dir, "big.ply", b.s, "vertex 1: coordinate 1e+300 is out of float range");

        Bytes c;
        c.text(ply_binary_header("binary_little_endian", 3, 1));
        c.put(0.f).put(0.f).put(0.f).put(1.f).put(std::numeric_limits<float>::quiet_NaN()).put(0.f);
        c.put(0.f).put(1.f).put(0.f).put(std::uint8_t{3}).put(0).put(1).put(2);
        check_bad_file(dir, "nan.ply", c.s, "vertex 1: non-finite coordinate");

        IndexedMesh nan_cube = unit_cube();
        nan_cube.positions[5].y() = std::numeric_limits<float>::infinity();
        check_bad_file(dir, "inf.stl", stl_binary(nan_cube), "non-finite coordinate");
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: header counts larger than the bytes present")
    {
        const fs::path dir = test::scratch_dir("io_bad_counts");
        Bytes b;
        b.text(ply_binary_header("binary_little_endian", 2147483647, 1));
        b.put(0.f).put(0.f).put(0.f).put(std::uint8_t{3}).put(0).put(0).put(0);
        // Each is rejected up front: nothing is reserved from a count (2^31
        // vertices would be 24 GiB), no request reaches 1 MiB (these files
        // are under 200 bytes).
        auto check_bounded = [&](const std::string& name, std::string_view text, const std::string& hint,
                                 long line = 0) {
            test::reset_largest_allocation();
            check_bad_file(dir, name, text, hint, line);
            CHECK(test::largest_allocation() < (std::size_t(1) << 20));
        };
        check_bounded("huge.ply", b.s, "header claims 2147483647 'vertex' elements");
        check_bounded("huge_faces.ply",
                       ply_binary_header("binary_little_endian", 3, 4000000000) + std::string(36 + 13, '\0'),
                       "header claims 4000000000 'face' elements");
        check_bounded("huge_ascii.ply",
                       "ply\nformat ascii 1.0\nelement vertex 2147483647\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                       "0 0 0\n",
                       "header claims 2147483647 'vertex' elements", 3);
        check_bounded("count64.ply",
                       ply_binary_header("binary_little_endian", 3, 18446744073709551615ull) + std::string(64, '\0'),
                       "header claims");
        check_bounded("huge.off", "OFF\n2147483647 1 0\n0 0 0\n", "header claims 2147483647 vertices", 2);
        check_bounded("huge_faces.off", "OFF 3 99999999999\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "header claims", 1);
        check_bounded("overflow.off", "OFF\n99999999999999999999999 1 0\n", "invalid vertex count", 2);

        // A binary STL whose count does not match its size.
        std::string stl = stl_binary(unit_cube());
        stl[80] = '\x7f';
        check_bounded("count.stl", stl, "binary STL header claims 127 triangles");
        fs::remove_all(dir);
    }

    TEST_CASE("the allocation watch of the test binary sees a large request")
    {
        // What makes the bounds above able to fail.
        test::reset_largest_allocation();
        // Through a volatile pointer: a new/delete pair whose memory is not
        // used may be elided (clang -O3 does), and this one must happen.
        void* (*volatile allocate)(std::size_t) = ::operator new;
        void* big = allocate(std::size_t(32) << 20);
        CHECK(test::largest_allocation() >= (std::size_t(32) << 20));
        ::operator delete(big);
        test::reset_largest_allocation();
        CHECK(test::largest_allocation() == 0);
    }

    TEST_CASE("bad input: faces with fewer than 3 or absurdly many vertices")
    {
        const fs::path dir = test::scratch_dir("io_bad_faces");
        check_bad_file(dir, "two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "face with 2 vertices", 4);
        check_bad_file(dir, "empty_f.obj", "v 0 0 0\nf\n", "face with 0 vertices", 2);
        const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
        check_bad_file(dir, "two.off", off + "2 0 1\n# padding\n", "face with 2 vertices", 6);
        check_bad_file(dir, "absurd.off", off + "1000000000 0 1 2\n", "face with 1000000000 vertices, more than the mesh's 3", 6);
        check_bad_file(dir, "short.off", off + "3 0 1\n# padding\n", "face lists 2 of its 3 vertex indices", 6);

        Bytes b;
        b.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n");
        b.put(0.f).put(0.f).put(0.f).put(1.f).put(0.f).put(0.f).put(0.f).put(1.f).put(0.f);
        Bytes absurd = b, two = b;
        absurd.put(std::int32_t{0x7fffffff}).put(0).put(1).put(2);
        check_bad_file(dir, "absurd.ply", absurd.s, "face 0: face with 2147483647 vertices, more than the mesh's 3");
        two.put(std::int32_t{2}).put(0).put(1).put(0);
        check_bad_file(dir, "two.ply", two.s, "face 0: face with 2 vertices");
        Bytes neg = b;
        neg.put(std::int32_t{-5}).put(0).put(1).put(2);
        check_bad_file(dir, "neg.ply", neg.s, "negative list length -5");
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: a mesh without triangles")
    {
        const fs::path dir = test::scratch_dir("io_bad_empty_mesh");
        check_bad_file(dir, "points.obj", "# only points\nv 0 0 0\nv 1 0 0\n", "no triangles");
        check_bad_file(dir, "comments.obj", "# nothing\n\n", "no triangles");
        check_bad_file(dir, "zero.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no triangles", 2);
        check_bad_file(dir, "comments.off", "# only a comment\n", "no content");
        check_bad_file(dir, "points.ply",
                       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                       "end_header\n0 0 0\n",
                       "no triangles");
        check_bad_file(dir, "zero.stl", std::string(80, ' ') + std::string(4, '\0'), "no triangles");
        check_bad_file(dir, "empty.stl", "solid x\nendsolid x\n", "no triangles");
        fs::remove_all(dir);
    }

    TEST_CASE("bad input: malformed headers and structure")
    {
        const fs::path dir = test::scratch_dir("io_bad_structure");
        const std::string tail = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        check_bad_file(dir, "fmt.ply", "ply\nformat binary_middle_endian 1.0\n" + tail, "unknown PLY format", 2);
        check_bad_file(dir, "type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n" + tail,
                       "unknown property type 'quad'", 4);
        check_bad_file(dir, "noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n" + tail + "0\n3 0 0 0\n",
                       "needs exactly one each of x, y and z", 3);
        check_bad_file(dir, "floatcount.ply",
                       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty list float int vertex_indices\nend_header\n",
                       "invalid list count type 'float'", 8);
        check_bad_file(dir, "noindices.ply",
                       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty int foo\nend_header\n0 0 0\n1\n",
                       "face element has no vertex_indices list", 7);
        check_bad_file(dir, "noformat.ply", "ply\nelement vertex 1\nend_header\n", "no format line", 3);
        check_bad_file(dir, "junk.ply", "ply\nformat ascii 1.0\nfoo bar\n", "unexpected header line 'foo bar'", 3);
        check_bad_file(dir, "binary.off", "OFF BINARY\n", "binary OFF is not supported", 1);
        check_bad_file(dir, "4d.off", "4OFF\n", "is not supported", 1);
        check_bad_file(dir, "solid.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n",
                       "facet with 2 vertices", 6);
        check_bad_file(dir, "keyword.stl", "solid x\nfacet normal 0 0 1\nouter lop\n", "expected 'loop', found 'lop'", 3);
        fs::remove_all(dir);
    }

    // ---- writing ------------------------------------------------------------

    TEST_CASE("write_mesh rejects unknown extensions and invalid meshes before touching the file")
    {
        const fs::path dir = test::scratch_dir("io_write_invalid");
        const fs::path target = dir / "keep.obj";
        write_mesh(target, unit_cube());
        const std::string before = read_bytes(target);

        try {
            write_mesh(dir / "mesh.xyz", unit_cube());
            FAIL("expected InvalidArgument");
        } catch (const InvalidArgument& e) {
            CHECK(contains(e.what(), "'.xyz'"));
        }
        CHECK_THROWS_AS(write_mesh(dir / "mesh.stl", unit_cube()), InvalidArgument);

        IndexedMesh bad_index = unit_cube();
        bad_index.triangles[3][1] = 99;
        IndexedMesh bad_position = unit_cube();
        bad_position.positions[2].z() = std::numeric_limits<float>::quiet_NaN();
        for (const IndexedMesh* bad : {&bad_index, &bad_position}) {
            for (const char* name : {"keep.obj", "keep.off", "keep.ply"}) {
                CAPTURE(name);
                if (name != std::string("keep.obj"))
                    write_mesh(dir / name, unit_cube());
                const std::string old = read_bytes(dir / name);
                CHECK_THROWS_AS(write_mesh(dir / name, *bad), InvalidArgument);
                CHECK(read_bytes(dir / name) == old);
            }
        }
        CHECK(read_bytes(target) == before);
        std::size_t entries = 0;
        for (const auto& e : fs::directory_iterator(dir)) {
            CAPTURE(e.path());
            CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
            ++entries;
        }
        CHECK(entries == 3);
        fs::remove_all(dir);
    }

    TEST_CASE("atomic write: missing or unwritable directory gives OutputError naming the path")
    {
        const fs::path dir = test::scratch_dir("io_atomic_dirs");
        const fs::path missing = dir / "no_such_dir" / "m.obj";
        check_write_error(missing, "No such file or directory");
        CHECK(!fs::exists(dir / "no_such_dir"));

        // Under a regular file, which is not a directory.
        write_bytes(dir / "plain", "x");
        CHECK_THROWS_AS(write_mesh(dir / "plain" / "m.obj", unit_cube()), OutputError);
        // Onto an existing directory.
        fs::create_directory(dir / "sub.obj");
        CHECK_THROWS_AS(write_mesh(dir / "sub.obj", unit_cube()), OutputError);

        // Unwritable: permission bits do not stop root, but /proc stops everyone.
        fs::path unwritable = "/proc/meshres_atomic_test.obj";
        if (::geteuid() != 0) {
            fs::create_directory(dir / "ro");
            fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
            unwritable = dir / "ro" / "m.obj";
        }
        check_write_error(unwritable, "cannot create a temporary file");
        std::error_code ec;
        fs::permissions(dir / "ro", fs::perms::owner_all, ec);
        fs::remove_all(dir);
    }

    TEST_CASE("atomic write: a device, FIFO or socket is refused, a symbolic link written through")
    {
        const fs::path dir = test::scratch_dir("io_atomic_special");
        // A FIFO (a device node would need root): a rename would replace it
        // with a regular file; it stays a FIFO and nothing is left beside it.
        const fs::path fifo = dir / "pipe.obj";
        REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
        check_write_error(fifo, "not a regular file");
        CHECK(fs::is_fifo(fifo));
        CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
        // /dev/null through a link: refused, and /dev/null is untouched.
        const fs::path to_null = dir / "null.obj";
        fs::create_symlink("/dev/null", to_null);
        CHECK_THROWS_AS(write_mesh(to_null, unit_cube()), OutputError);
        CHECK(fs::is_character_file("/dev/null"));
        CHECK(fs::is_symlink(to_null));
        // A link to a regular file: the file gets the contents, the link stays.
        write_bytes(dir / "real.txt", "old\n");
        const fs::path link = dir / "link.txt";
        fs::create_symlink("real.txt", link);
        write_file_atomically(link, "new\n");
        CHECK(fs::is_symlink(link));
        CHECK(read_bytes(dir / "real.txt") == "new\n");
        fs::remove_all(dir);
    }

    TEST_CASE("atomic write: a failing writer leaves the old file and no temporary")
    {
        const fs::path dir = test::scratch_dir("io_atomic_fail");
        const fs::path target = dir / "data.txt";
        write_file_atomically(target, "old contents\n");
        CHECK(read_bytes(target) == "old contents\n");

        CHECK_THROWS_AS(write_file_atomically(target,
                                              [](std::ostream& os) {
                                                  os << "partial";
                                                  throw std::runtime_error("writer failed");
                                              }),
                        std::runtime_error);
        CHECK(read_bytes(target) == "old contents\n");

        try {
            write_file_atomically(target, [](std::ostream& os) {
                os << "partial";
                os.setstate(std::ios::badbit);
            });
            FAIL("expected OutputError");
        } catch (const OutputError& e) {
            CHECK(contains(e.what(), target.string()));
            CHECK(contains(e.what(), "write failed"));
        }
        CHECK(read_bytes(target) == "old contents\n");

        // A successful replace keeps the old file's permissions.
        fs::permissions(target, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
        write_file_atomically(target, "new\n");
        CHECK(read_bytes(target) == "new\n");
        CHECK(fs::status(target).permissions() == (fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read));

        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(dir))
            names.push_back(e.path().filename().string());
        CHECK(names == std::vector<std::string>{"data.txt"});
        fs::remove_all(dir);
    }

    TEST_CASE("OutputFiles: several files replace theirs together, or none does")
    {
        const fs::path dir = test::scratch_dir("io_output_files");
        auto names = [&] {
            std::vector<std::string> out;
            for (const auto& e : fs::directory_iterator(dir))
                out.push_back(e.path().filename().string());
            std::sort(out.begin(), out.end());
            return out;
        };
        write_file_atomically(dir / "a.txt", "old a\n");
        write_file_atomically(dir / "b.txt", "old b\n");
        // nothing is replaced before commit(), and nothing at all when a later file fails
        {
            OutputFiles files;
            CHECK(files.add(dir / "a.txt", "new a\n") == 6);
            CHECK(read_bytes(dir / "a.txt") == "old a\n");
            CHECK(names().size() == 3); // a.txt, b.txt and a's temporary
            fs::create_directory(dir / "c.txt");
            CHECK_THROWS_AS(files.add(dir / "c.txt", "c\n"), OutputError);
        } // destroyed without commit
        CHECK(read_bytes(dir / "a.txt") == "old a\n");
        CHECK(names() == std::vector<std::string>{"a.txt", "b.txt", "c.txt"});
        // a writer that throws
        {
            OutputFiles files;
            files.add(dir / "a.txt", "new a\n");
            CHECK_THROWS_AS(files.add(dir / "b.txt",
                                      [](std::ostream& os) {
                                          os << "partial";
                                          throw std::runtime_error("writer failed");
                                      }),
                            std::runtime_error);
        }
        CHECK(read_bytes(dir / "a.txt") == "old a\n");
        CHECK(read_bytes(dir / "b.txt") == "old b\n");
        CHECK(names() == std::vector<std::string>{"a.txt", "b.txt", "c.txt"});
        // the same destination twice, also through a symbolic link, is refused
        {
            OutputFiles files;
            files.add(dir / "a.txt", "new a\n");
            CHECK_THROWS_AS(files.add(dir / "." / "a.txt", "again\n"), OutputError);
            fs::create_symlink(dir / "b.txt", dir / "link.txt");
            files.add(dir / "b.txt", "new b\n");
            try {
                files.add(dir / "link.txt", "through the link\n");
                FAIL("expected OutputError");
            } catch (const OutputError& e) {
                CHECK(contains(e.what(), "link.txt"));
                CHECK(contains(e.what(), "an output of the same run"));
            }
            // commit() after a refused add: the files added before it
            files.commit();
        }
        CHECK(read_bytes(dir / "a.txt") == "new a\n");
        CHECK(read_bytes(dir / "b.txt") == "new b\n");
        CHECK(names() == std::vector<std::string>{"a.txt", "b.txt", "c.txt", "link.txt"});
        // a .gltf and its .bin: both or neither (the .bin is written first)
        write_file_atomically(dir / "m.bin", "old bin\n");
        fs::create_directory(dir / "m.gltf");
        CHECK_THROWS_AS(write_mesh(dir / "m.gltf", unit_cube()), OutputError);
        CHECK(read_bytes(dir / "m.bin") == "old bin\n");
        fs::remove_all(dir);
    }

    TEST_CASE("atomic write works with a bare file name (current directory)")
    {
        const fs::path dir = test::scratch_dir("io_atomic_cwd");
        const fs::path old_cwd = fs::current_path();
        fs::current_path(dir);
        write_mesh("bare.off", unit_cube());
        fs::current_path(old_cwd);
        CHECK(read_mesh(dir / "bare.off").n_faces() == 12);
        fs::remove_all(dir);
    }

    // ---- real meshes ------------------------------------------------------------

    TEST_CASE("the shared real meshes read with the documented sizes")
    {
        struct Entry
        {
            const char* name;
            std::size_t v, f;
        };
        const Entry table[] = {
            {"femur.off", 3897, 7798},         {"fandisk.off", 6475, 12946},
            {"cylinder_locally_refined.off", 8285, 16442}, {"elephant-with-holes.off", 2798, 4463},
            {"three_peaks.off", 1907, 3671},   {"blobby.off", 2027, 4050},
            {"knot1.off", 3200, 6400},         {"camel.off", 9770, 19536},
            {"anchor_dense.off", 3793, 7598},
        };
        for (const Entry& e : table) {
            const auto path = test::shared_mesh(e.name);
            if (!path) {
                MESSAGE("skipping ", e.name, ": not found in ", test::shared_data_dir().string());
                continue;
            }
            CAPTURE(e.name);
            const IndexedMesh m = read_mesh(*path);
            CHECK(m.n_vertices() == e.v);
            CHECK(m.n_faces() == e.f);
        }
    }
}
