// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Private to core/io: the per-format parsers and the small scanning helpers
/// they share. Every parser works on the whole file in memory, throws
/// `InputError(name, ..., line)` on any problem and returns a mesh with at
/// least one triangle and all indices in range.

#include "core/error.h"
#include "core/indexed_mesh.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>

namespace meshres::io_detail {

IndexedMesh read_obj(std::string_view data, const std::string& name);
IndexedMesh read_off(std::string_view data, const std::string& name);
IndexedMesh read_ply(std::string_view data, const std::string& name);
IndexedMesh read_stl(std::string_view data, const std::string& name);

/// `s` made safe to embed in a message: quoted, at most 40 characters,
/// non-printable bytes as \xNN (garbage input must not garble the terminal).
std::string quote(std::string_view s);

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// A whitespace tokenizer over a text buffer that knows line boundaries and
/// the 1-based line number, optionally treating '#' to end of line as a comment.
class TextScanner
{
public:
    explicit TextScanner(std::string_view data, bool hash_comments, long first_line = 1)
        : p_(data.data()), end_(data.data() + data.size()), line_(first_line), comments_(hash_comments)
    {
    }

    /// Next token on the current line; false (without moving) at its end.
    bool token_on_line(std::string_view& tok)
    {
        skip_blanks();
        if (p_ == end_ || *p_ == '\n')
            return false;
        const char* b = p_;
        while (p_ != end_ && !is_space(*p_) && *p_ != '\n' && !(comments_ && *p_ == '#'))
            ++p_;
        tok = std::string_view(b, static_cast<std::size_t>(p_ - b));
        return true;
    }

    /// Next token, crossing line ends and comments; false at end of input.
    bool token(std::string_view& tok)
    {
        for (;;) {
            if (token_on_line(tok))
                return true;
            if (!next_line())
                return false;
        }
    }

    /// Skips the rest of the current line; false when there is no next line
    /// (a final newline does not start one, so EOF errors name the last line).
    bool next_line()
    {
        const void* nl = p_ == end_ ? nullptr : std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
        if (!nl) {
            p_ = end_;
            return false;
        }
        p_ = static_cast<const char*>(nl) + 1;
        if (p_ == end_)
            return false; // a final newline ends the last line; EOF errors report it
        ++line_;
        return true;
    }

    /// True when only blanks/comments remain on the current line.
    bool line_is_done()
    {
        skip_blanks();
        return p_ == end_ || *p_ == '\n';
    }

    long line() const { return line_; }
    std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
    bool at_end() const { return p_ == end_; }

private:
    void skip_blanks()
    {
        while (p_ != end_ && is_space(*p_))
            ++p_;
        if (comments_ && p_ != end_ && *p_ == '#') {
            const void* nl = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
            p_ = nl ? static_cast<const char*>(nl) : end_;
        }
    }

    const char* p_;
    const char* end_;
    long line_;
    bool comments_;
};

/// Parses a whole token as an integer; false if it is not one or overflows.
template <class Int>
bool parse_int(std::string_view tok, Int& out)
{
    if (!tok.empty() && tok.front() == '+')
        tok.remove_prefix(1);
    auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
    return ec == std::errc() && ptr == tok.data() + tok.size() && !tok.empty();
}

enum class NumberStatus { ok, invalid, not_finite, out_of_range };

/// Parses a whole token as a float, correctly rounded (so shortest-form
/// output reads back bit-exactly). Values beyond float range are
/// out_of_range; values below it underflow to subnormal/zero silently.
inline NumberStatus parse_float(std::string_view tok, float& out)
{
    // from_chars rejects a leading '+', which some writers emit.
    if (tok.size() > 1 && tok.front() == '+' && tok[1] != '-')
        tok.remove_prefix(1);
    const char* b = tok.data();
    const char* e = b + tok.size();
    auto [ptr, ec] = std::from_chars(b, e, out);
    if (ec == std::errc::result_out_of_range) {
        // Distinguish overflow (an error) from underflow (harmless) via double.
        double d = 0;
        auto r = std::from_chars(b, e, d);
        if (r.ec == std::errc::result_out_of_range || std::abs(d) > std::numeric_limits<float>::max())
            return NumberStatus::out_of_range;
        if (r.ptr != e)
            return NumberStatus::invalid;
        out = static_cast<float>(d);
        return NumberStatus::ok;
    }
    if (ec != std::errc() || ptr != e || tok.empty())
        return NumberStatus::invalid;
    if (!std::isfinite(out))
        return NumberStatus::not_finite;
    return NumberStatus::ok;
}

/// A coordinate token as float, or InputError with a precise hint.
inline float parse_coordinate(std::string_view tok, const std::string& name, long line)
{
    float v = 0;
    switch (parse_float(tok, v)) {
    case NumberStatus::ok: return v;
    case NumberStatus::invalid: throw InputError(name, "invalid number " + quote(tok), line);
    case NumberStatus::not_finite: throw InputError(name, "non-finite coordinate " + quote(tok), line);
    case NumberStatus::out_of_range:
        throw InputError(name, "coordinate " + quote(tok) + " is out of float range", line);
    }
    return v;
}

/// Throws the standard "no triangles" error when a parser produced none.
inline void require_triangles(const IndexedMesh& mesh, const std::string& name)
{
    if (mesh.triangles.empty())
        throw InputError(name, "no triangles");
}

} // namespace meshres::io_detail
