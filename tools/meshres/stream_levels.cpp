// Copyright meshres developers. MIT licence.
#include "tools/meshres/stream_levels.h"

#include "core/error.h"
#include "core/metrics/edge_stats.h"
#include "stream/format.h"
#include "stream/stream.h"

#include <algorithm>
#include <charconv>
#include <fstream>

namespace meshres::cli {

std::vector<unsigned> parse_level_list(const std::string& text)
{
    if (text == "all")
        return {};
    std::vector<unsigned> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = std::min(text.find(',', start), text.size());
        const std::string item = text.substr(start, comma - start);
        unsigned v = 0;
        const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
        if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() || v >= stream::kInputLevel)
            throw InvalidArgument("--levels: '" + text + "' is not 'all' or a comma-separated list of levels (0,1,3)");
        out.push_back(v);
        start = comma + 1;
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

unsigned stream_level_count(const std::filesystem::path& path)
{
    // The file header alone says how many levels there are.
    std::ifstream f(path, std::ios::binary);
    char header[stream::kFileHeaderSize];
    f.read(header, sizeof header);
    stream::Decoder d(stream::kInputLevel, path.string());
    if (f.gcount() > 0)
        d.feed(header, static_cast<std::size_t>(f.gcount()));
    if (!d.header_read() || d.level_count() == 0) {
        stream::read_file(path, 0); // throws the reader's own InputError
        throw InputError(path.string(), "not a progressive stream with levels");
    }
    return d.level_count();
}

std::vector<ExportLevel> read_stream_levels(const std::filesystem::path& path, std::vector<unsigned> levels)
{
    const std::string name = path.string();
    const unsigned count = stream_level_count(path);
    if (levels.empty())
        for (unsigned k = 0; k < count; ++k)
            levels.push_back(k);
    for (const unsigned k : levels)
        if (k >= count)
            throw InvalidArgument("--levels: level " + std::to_string(k) + " is not in " + name + " (levels 0.." +
                                  std::to_string(int(count) - 1) + ")");
    std::vector<ExportLevel> out;
    for (const unsigned k : levels) {
        const stream::Decoder d = stream::read_file(path, static_cast<std::uint16_t>(k));
        if (!d.error().empty() || !d.stopped())
            throw InputError(name, "level " + std::to_string(k) + " is not reached" +
                                       (d.error().empty() ? std::string() : ": " + d.error()));
        const auto block = std::find_if(d.blocks().rbegin(), d.blocks().rend(), [&](const stream::BlockInfo& b) {
            return b.ends_level && b.level == k;
        });
        if (block == d.blocks().rend())
            throw InputError(name, "no block ends level " + std::to_string(k));
        ExportLevel l;
        l.level = k;
        l.mesh = d.mesh().to_indexed();
        if (l.mesh.n_vertices() != block->vertices || l.mesh.n_faces() != block->faces)
            throw InputError(name, "level " + std::to_string(k) + " decodes to " + std::to_string(l.mesh.n_vertices()) +
                                       " vertices and " + std::to_string(l.mesh.n_faces()) +
                                       " faces but its header says " + std::to_string(block->vertices) + " and " +
                                       std::to_string(block->faces));
        l.resolution = block->resolution;
        l.error = block->error;
        l.spread = edge_length_stats(l.mesh).spread;
        out.push_back(std::move(l));
    }
    return out;
}

} // namespace meshres::cli
