// Copyright meshres developers. MIT licence.
// STL, ascii and binary. Binary is recognised by its size (84 + 50 n bytes
// for the n in its header), not by a "solid" prefix: many binary writers
// start the 80-byte header with "solid". Normals and attribute bytes are
// ignored. The triangle soup is welded exactly (see weld_exact).

#include "core/io/mesh_io.h"
#include "core/io/readers.h"

namespace meshres::io_detail {

namespace {

constexpr std::size_t header_bytes = 84, record_bytes = 50;

std::uint32_t load_u32_le(const char* p)
{
    unsigned char b[4];
    std::memcpy(b, p, 4);
    return std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 | std::uint32_t{b[3]} << 24;
}

float load_f32_le(const char* p) { return std::bit_cast<float>(load_u32_le(p)); }

bool looks_like_text(std::string_view data)
{
    for (char ch : data) {
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 && c != '\n' && c != '\r' && c != '\t' && c != '\v' && c != '\f')
            return false;
        if (c >= 0x7f)
            return false;
    }
    return true;
}

bool starts_with_solid(std::string_view data)
{
    std::size_t i = 0;
    while (i < data.size() && (is_space(data[i]) || data[i] == '\n'))
        ++i;
    return data.substr(i, 5) == "solid";
}

bool equals_nocase(std::string_view a, std::string_view lower)
{
    if (a.size() != lower.size())
        return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        char c = a[i];
        if (c >= 'A' && c <= 'Z')
            c = static_cast<char>(c - 'A' + 'a');
        if (c != lower[i])
            return false;
    }
    return true;
}

IndexedMesh read_binary(std::string_view data, std::uint64_t n, const std::string& name)
{
    IndexedMesh mesh;
    mesh.positions.reserve(3 * n); // n was checked against the file size
    mesh.triangles.reserve(n);
    const char* p = data.data() + header_bytes;
    for (std::uint64_t i = 0; i < n; ++i, p += record_bytes) {
        for (int v = 0; v < 3; ++v) {
            const char* q = p + 12 + 12 * v; // skip the normal
            const Eigen::Vector3f x(load_f32_le(q), load_f32_le(q + 4), load_f32_le(q + 8));
            if (!x.allFinite())
                throw InputError(name, "triangle " + std::to_string(i) + ": non-finite coordinate");
            mesh.positions.push_back(x);
        }
        const auto b = static_cast<std::uint32_t>(3 * i);
        mesh.triangles.push_back({b, b + 1, b + 2});
    }
    return mesh;
}

struct AsciiParser
{
    const std::string& name;
    TextScanner scan;
    IndexedMesh mesh;

    std::string_view word()
    {
        std::string_view tok;
        if (!scan.token(tok))
            throw InputError(name, "unexpected end of file (missing 'endsolid'?)", scan.line());
        return tok;
    }

    void expect(std::string_view lower)
    {
        const std::string_view tok = word();
        if (!equals_nocase(tok, lower))
            throw InputError(name, "expected '" + std::string(lower) + "', found " + quote(tok), scan.line());
    }

    void facet()
    {
        expect("normal");
        for (int k = 0; k < 3; ++k)
            (void)parse_coordinate(word(), name, scan.line());
        expect("outer");
        expect("loop");
        int count = 0;
        for (;;) {
            const std::string_view tok = word();
            if (equals_nocase(tok, "endloop"))
                break;
            if (!equals_nocase(tok, "vertex"))
                throw InputError(name, "expected 'vertex' or 'endloop', found " + quote(tok), scan.line());
            if (++count > 3)
                throw InputError(name, "facet with more than 3 vertices", scan.line());
            Eigen::Vector3f x;
            for (int k = 0; k < 3; ++k)
                x[k] = parse_coordinate(word(), name, scan.line());
            mesh.positions.push_back(x);
        }
        if (count != 3)
            throw InputError(name, "facet with " + std::to_string(count) + " vertices (3 needed)", scan.line());
        expect("endfacet");
        const auto b = static_cast<std::uint32_t>(mesh.positions.size() - 3);
        mesh.triangles.push_back({b, b + 1, b + 2});
    }

    IndexedMesh run()
    {
        std::string_view tok;
        while (scan.token(tok)) {
            if (!equals_nocase(tok, "solid"))
                throw InputError(name, "expected 'solid', found " + quote(tok), scan.line());
            scan.next_line(); // the solid's name
            for (;;) {
                tok = word();
                if (equals_nocase(tok, "endsolid")) {
                    scan.next_line();
                    break;
                }
                if (!equals_nocase(tok, "facet"))
                    throw InputError(name, "expected 'facet' or 'endsolid', found " + quote(tok), scan.line());
                if (mesh.positions.size() > 0xFFFFFFFFu - 3)
                    throw InputError(name, "too many vertices", scan.line());
                facet();
            }
        }
        return std::move(mesh);
    }
};

} // namespace

IndexedMesh read_stl(std::string_view data, const std::string& name)
{
    IndexedMesh mesh;
    const std::uint64_t size = data.size();
    const std::uint64_t n = size >= header_bytes ? load_u32_le(data.data() + 80) : 0;
    if (size >= header_bytes && size == header_bytes + record_bytes * n) {
        if (n == 0)
            throw InputError(name, "no triangles (binary STL with a triangle count of 0)");
        mesh = read_binary(data, n, name);
    } else if (starts_with_solid(data) && looks_like_text(data)) {
        mesh = AsciiParser{name, TextScanner(data, /*hash_comments=*/false), {}}.run();
    } else if (size >= header_bytes) {
        throw InputError(name, "binary STL header claims " + std::to_string(n) + " triangles (" +
                                   std::to_string(header_bytes + record_bytes * n) + " bytes) but the file has " +
                                   std::to_string(size) + " bytes (truncated or not an STL file)");
    } else {
        throw InputError(name, "not an STL file: too short for binary STL and not ascii 'solid'");
    }
    require_triangles(mesh, name);
    weld_exact(mesh);
    return mesh;
}

} // namespace meshres::io_detail
