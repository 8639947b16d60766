// Copyright meshres developers. MIT licence.
// Object File Format: `[ST][C][N]OFF`, then `nv nf ne` (possibly on the header
// line), nv vertex lines, nf polygon lines. '#' starts a comment. One vertex
// per line: values after x y z (normals, colours, texture coordinates of the
// NOFF/COFF/STOFF variants) are skipped, as are face colours after the
// indices; a face's indices must be on its count's line.

#include "core/io/readers.h"

#include <algorithm>

namespace meshres::io_detail {

namespace {

/// True for `OFF` with any of the optional ST / C / N prefixes in order.
bool is_off_keyword(std::string_view tok)
{
    for (std::string_view prefix : {"ST", "C", "N"})
        if (tok.starts_with(prefix))
            tok.remove_prefix(prefix.size());
    return tok == "OFF";
}

bool is_nd_keyword(std::string_view tok) { return tok.ends_with("OFF") && (tok.find('4') != tok.npos || tok.find('n') != tok.npos); }

struct OffParser
{
    const std::string& name;
    TextScanner scan;

    std::string_view need_token(const char* what)
    {
        std::string_view tok;
        if (!scan.token(tok))
            throw InputError(name, std::string("unexpected end of file: expected ") + what, scan.line());
        return tok;
    }

    std::uint64_t need_count(const char* what)
    {
        const std::string_view tok = need_token(what);
        std::uint64_t v = 0;
        if (!parse_int(tok, v))
            throw InputError(name, std::string("invalid ") + what + " " + quote(tok), scan.line());
        return v;
    }

    IndexedMesh run()
    {
        std::string_view tok;
        if (!scan.token(tok))
            throw InputError(name, "no content (only comments or blank lines)", scan.line());
        std::string_view first_count;
        if (is_off_keyword(tok)) {
            std::string_view next;
            if (scan.token_on_line(next)) {
                if (next == "BINARY")
                    throw InputError(name, "binary OFF is not supported", scan.line());
                first_count = next; // counts on the header line
            }
        } else if (is_nd_keyword(tok)) {
            throw InputError(name, "4D / nD OFF (" + quote(tok) + ") is not supported", scan.line());
        } else {
            std::uint64_t dummy = 0;
            // The keyword is optional in the original spec: a number starts the counts.
            if (!parse_int(tok, dummy))
                throw InputError(name, "not an OFF file: expected 'OFF' header, found " + quote(tok), scan.line());
            first_count = tok;
        }

        std::uint64_t nv = 0;
        if (first_count.empty()) {
            nv = need_count("vertex count");
        } else if (!parse_int(first_count, nv)) {
            throw InputError(name, "invalid vertex count " + quote(first_count), scan.line());
        }
        const std::uint64_t nf = need_count("face count");
        std::string_view ne;
        if (scan.token_on_line(ne)) {
            std::uint64_t dummy = 0;
            if (!parse_int(ne, dummy))
                throw InputError(name, "invalid edge count " + quote(ne), scan.line());
        }
        if (!scan.line_is_done())
            throw InputError(name, "unexpected data after the counts", scan.line());
        const long count_line = scan.line();
        scan.next_line();

        if (nv == 0)
            throw InputError(name, "no vertices (header says 0)", count_line);
        if (nf == 0)
            throw InputError(name, "no triangles (header says 0 faces)", count_line);
        // Each vertex line takes >= 6 bytes ("0 0 0\n"), each face >= 8 ("3 0 1 2\n"):
        // check before reserving anything from these untrusted counts.
        const std::uint64_t rest = scan.remaining();
        if (nv > rest || nf > rest || 6 * nv + 8 * nf > rest + 1)
            throw InputError(name, "header claims " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                                       " faces but only " + std::to_string(rest) + " bytes follow (truncated file?)",
                             count_line);
        if (nv > 0xFFFFFFFFull)
            throw InputError(name, "too many vertices", count_line);

        IndexedMesh mesh;
        mesh.positions.reserve(nv);
        mesh.triangles.reserve(nf);
        for (std::uint64_t i = 0; i < nv; ++i) {
            Eigen::Vector3f p;
            if (!scan.token(tok))
                throw InputError(name, "unexpected end of file: expected " + std::to_string(nv) + " vertices, found " +
                                           std::to_string(i),
                                 scan.line());
            p[0] = parse_coordinate(tok, name, scan.line());
            for (int k = 1; k < 3; ++k) {
                if (!scan.token_on_line(tok))
                    throw InputError(name, "vertex needs 3 coordinates", scan.line());
                p[k] = parse_coordinate(tok, name, scan.line());
            }
            mesh.positions.push_back(p);
            scan.next_line();
        }
        for (std::uint64_t i = 0; i < nf; ++i) {
            if (!scan.token(tok))
                throw InputError(name, "unexpected end of file: expected " + std::to_string(nf) + " faces, found " +
                                           std::to_string(i),
                                 scan.line());
            std::uint64_t n = 0;
            if (!parse_int(tok, n))
                throw InputError(name, "invalid face vertex count " + quote(tok), scan.line());
            if (n < 3)
                throw InputError(name, "face with " + std::to_string(n) + " vertices (at least 3 needed)", scan.line());
            if (n > nv)
                throw InputError(name, "face with " + std::to_string(n) + " vertices, more than the mesh's " +
                                           std::to_string(nv),
                                 scan.line());
            std::uint32_t first = 0, prev = 0;
            for (std::uint64_t k = 0; k < n; ++k) {
                if (!scan.token_on_line(tok))
                    throw InputError(name, "face lists " + std::to_string(k) + " of its " + std::to_string(n) +
                                               " vertex indices",
                                     scan.line());
                std::int64_t v = 0;
                if (!parse_int(tok, v))
                    throw InputError(name, "invalid vertex index " + quote(tok), scan.line());
                if (v < 0 || static_cast<std::uint64_t>(v) >= nv)
                    throw InputError(name, "vertex index " + std::to_string(v) + " out of range (mesh has " +
                                               std::to_string(nv) + " vertices)",
                                     scan.line());
                const auto u = static_cast<std::uint32_t>(v);
                if (k == 0)
                    first = u;
                else if (k >= 2)
                    mesh.triangles.push_back({first, prev, u});
                prev = u;
            }
            scan.next_line(); // face colours, if any
        }
        return mesh;
    }
};

} // namespace

IndexedMesh read_off(std::string_view data, const std::string& name)
{
    OffParser parser{name, TextScanner(data, /*hash_comments=*/true)};
    return parser.run();
}

} // namespace meshres::io_detail
