// Copyright meshres developers. MIT licence.
// Wavefront OBJ: `v` and `f` lines; everything else (vt, vn, g, o, s,
// usemtl, mtllib, l, p, ...) is ignored.

#include "core/io/readers.h"

namespace meshres::io_detail {

namespace {

bool is_keyword(std::string_view tok)
{
    for (char c : tok) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
        if (!ok)
            return false;
    }
    return true;
}

struct ObjParser
{
    const std::string& name;
    TextScanner scan;
    IndexedMesh mesh;
    // Forward references are legal in practice; the largest is checked at the end.
    std::int64_t max_forward = -1;
    long max_forward_line = 0;

    /// One `f` token (`i`, `i/t`, `i//n`, `i/t/n`) as a 0-based index.
    std::uint32_t vertex_ref(std::string_view tok)
    {
        const std::string_view idx = tok.substr(0, tok.find('/'));
        std::int64_t i = 0;
        if (!parse_int(idx, i))
            throw InputError(name, "invalid face vertex " + quote(tok), scan.line());
        const auto n = static_cast<std::int64_t>(mesh.positions.size());
        if (i == 0)
            throw InputError(name, "vertex index 0 in face (OBJ indices start at 1)", scan.line());
        if (i < 0) {
            // Relative: -1 is the most recent vertex.
            if (-i > n)
                throw InputError(name, "relative vertex index " + std::to_string(i) + " refers before the first vertex (only " +
                                           std::to_string(n) + " defined so far)",
                                 scan.line());
            return static_cast<std::uint32_t>(n + i);
        }
        if (i > std::int64_t{0xFFFFFFFF})
            throw InputError(name, "vertex index " + std::to_string(i) + " is out of range", scan.line());
        if (i > n && i > max_forward) {
            max_forward = i;
            max_forward_line = scan.line();
        }
        return static_cast<std::uint32_t>(i - 1);
    }

    void vertex_line()
    {
        Eigen::Vector3f p;
        for (int k = 0; k < 3; ++k) {
            std::string_view tok;
            if (!scan.token_on_line(tok))
                throw InputError(name, "vertex needs 3 coordinates", scan.line());
            p[k] = parse_coordinate(tok, name, scan.line());
        }
        // Optional w or per-vertex colour values follow; they are ignored.
        if (mesh.positions.size() >= 0xFFFFFFFFu)
            throw InputError(name, "too many vertices", scan.line());
        mesh.positions.push_back(p);
    }

    void face_line()
    {
        std::string_view tok;
        std::uint32_t first = 0, prev = 0;
        std::size_t count = 0;
        while (scan.token_on_line(tok)) {
            const std::uint32_t v = vertex_ref(tok);
            if (count == 0)
                first = v;
            else if (count >= 2)
                mesh.triangles.push_back({first, prev, v}); // fan triangulation
            prev = v;
            ++count;
        }
        if (count < 3)
            throw InputError(name, "face with " + std::to_string(count) + " vertices (at least 3 needed)",
                             scan.line());
    }

    IndexedMesh run()
    {
        do {
            std::string_view key;
            if (!scan.token_on_line(key))
                continue;
            if (key == "v")
                vertex_line();
            else if (key == "f")
                face_line();
            else if (!is_keyword(key))
                throw InputError(name, "unexpected data " + quote(key) + " (not an OBJ statement)", scan.line());
        } while (scan.next_line());

        if (max_forward > static_cast<std::int64_t>(mesh.positions.size()))
            throw InputError(name, "vertex index " + std::to_string(max_forward) + " is out of range (file has " +
                                       std::to_string(mesh.positions.size()) + " vertices)",
                             max_forward_line);
        require_triangles(mesh, name);
        return std::move(mesh);
    }
};

} // namespace

IndexedMesh read_obj(std::string_view data, const std::string& name)
{
    ObjParser parser{name, TextScanner(data, /*hash_comments=*/true), {}};
    return parser.run();
}

} // namespace meshres::io_detail
