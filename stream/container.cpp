// Copyright meshres developers. MIT licence.
// File and block headers, checksums and zstd sections (stream/FORMAT.md).

#include "stream/container.h"

#include "core/error.h"

#include <xxhash.h>
#include <zstd.h>

#include <cmath>
#include <cstring>
#include <memory>

namespace meshres::stream::detail {

namespace {

template <class T>
void put(std::string& s, T v)
{
    s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <class T>
T get(const std::uint8_t* p)
{
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
}

} // namespace

Quantization FileHeader::quantization() const
{
    if (!quantized())
        return {};
    return Quantization::over_box(quantization_bits, Eigen::Vector3f(bbox_min[0], bbox_min[1], bbox_min[2]),
                                  Eigen::Vector3f(bbox_max[0], bbox_max[1], bbox_max[2]));
}

std::string serialize(const FileHeader& h)
{
    std::string s;
    s.append(kFileMagic, 4);
    put(s, h.version);
    put(s, h.flags);
    put(s, h.levels);
    put(s, h.blocks);
    put(s, h.records);
    for (float v : h.bbox_min)
        put(s, v);
    for (float v : h.bbox_max)
        put(s, v);
    put(s, h.quantization_bits);
    s.append(7, '\0');
    put(s, std::uint64_t(XXH64(s.data(), s.size(), 0)));
    return s;
}

bool parse_file_header(const std::uint8_t* b, FileHeader& h, std::string& why)
{
    if (std::memcmp(b, kFileMagic, 4) != 0)
        return why = "not a meshres stream (bad magic)", false;
    const std::uint16_t version = get<std::uint16_t>(b + 4);
    // The version is read before the checksum: a version 1 file has a
    // shorter header, so its checksum is elsewhere.
    if (version != kVersion)
        return why = "stream version " + std::to_string(version) +
                     (version > kVersion ? " is newer than this reader (version " : " is no longer supported (this reader reads version ") +
                     std::to_string(kVersion) + "); rebuild it with meshres build",
               false;
    if (get<std::uint64_t>(b + 56) != XXH64(b, 56, 0))
        return why = "file header checksum mismatch", false;
    h.version = version;
    h.flags = get<std::uint16_t>(b + 6);
    h.levels = get<std::uint32_t>(b + 8);
    h.blocks = get<std::uint32_t>(b + 12);
    h.records = get<std::uint64_t>(b + 16);
    for (int i = 0; i < 3; ++i)
    {
        h.bbox_min[i] = get<float>(b + 24 + 4 * i);
        h.bbox_max[i] = get<float>(b + 36 + 4 * i);
    }
    h.quantization_bits = b[48];
    if ((h.flags & ~(kFlagQuantized | kFlagKeptStays)) != 0)
        return why = "unsupported stream flags " + std::to_string(h.flags), false;
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(h.bbox_min[i]) || !std::isfinite(h.bbox_max[i]) || h.bbox_min[i] > h.bbox_max[i])
            return why = "bad bounding box in the file header", false;
    if (h.quantized() != (h.quantization_bits != 0) ||
        (h.quantized() && (h.quantization_bits < kMinQuantizationBits || h.quantization_bits > kMaxQuantizationBits)))
        return why = "bad quantization (" + std::to_string(int(h.quantization_bits)) + " bits)", false;
    if (h.blocks == 0 || h.levels == 0)
        return why = "the stream declares no blocks or no levels", false;
    return true;
}

std::string serialize_block(const BlockHeader& h, const std::string& payload)
{
    std::string s;
    s.append(kBlockMagic, 4);
    put(s, std::uint8_t(h.kind));
    put(s, h.flags);
    put(s, h.level);
    put(s, std::uint32_t(payload.size()));
    put(s, h.raw_size);
    put(s, h.items);
    put(s, h.items2);
    put(s, h.vertices);
    put(s, h.faces);
    put(s, h.resolution);
    put(s, h.error);
    XXH64_state_t* st = XXH64_createState();
    XXH64_reset(st, 0);
    XXH64_update(st, s.data(), s.size());
    XXH64_update(st, payload.data(), payload.size());
    put(s, std::uint64_t(XXH64_digest(st)));
    XXH64_freeState(st);
    return s + payload;
}

bool parse_block_header(const std::uint8_t* b, BlockHeader& h, std::string& why)
{
    if (std::memcmp(b, kBlockMagic, 4) != 0)
        return why = "bad block magic", false;
    if (b[4] != std::uint8_t(BlockKind::base) && b[4] != std::uint8_t(BlockKind::refinement))
        return why = "unknown block kind " + std::to_string(int(b[4])), false;
    h.kind = BlockKind(b[4]);
    h.flags = b[5];
    h.level = get<std::uint16_t>(b + 6);
    h.stored_size = get<std::uint32_t>(b + 8);
    h.raw_size = get<std::uint32_t>(b + 12);
    h.items = get<std::uint32_t>(b + 16);
    h.items2 = get<std::uint32_t>(b + 20);
    h.vertices = get<std::uint32_t>(b + 24);
    h.faces = get<std::uint32_t>(b + 28);
    h.resolution = get<float>(b + 32);
    h.error = get<float>(b + 36);
    return true;
}

bool block_checksum_ok(const std::uint8_t* header, const std::uint8_t* payload, std::uint32_t stored_size)
{
    XXH64_state_t* st = XXH64_createState();
    XXH64_reset(st, 0);
    XXH64_update(st, header, 40);
    XXH64_update(st, payload, stored_size);
    const bool ok = XXH64_digest(st) == get<std::uint64_t>(header + 40);
    XXH64_freeState(st);
    return ok;
}

std::string pack_sections(const std::vector<std::string>& sections, int zstd_level, std::uint32_t& raw_total)
{
    std::string table, frames;
    table.push_back(char(sections.size()));
    std::uint64_t total = 0;
    for (const std::string& raw : sections)
    {
        std::string packed;
        if (!raw.empty())
        {
            packed.resize(ZSTD_compressBound(raw.size()));
            const std::size_t n = ZSTD_compress(packed.data(), packed.size(), raw.data(), raw.size(), zstd_level);
            if (ZSTD_isError(n))
                throw InvalidArgument(std::string("zstd: ") + ZSTD_getErrorName(n));
            packed.resize(n);
        }
        total += raw.size();
        put(table, std::uint32_t(packed.size()));
        put(table, std::uint32_t(raw.size()));
        frames += packed;
    }
    if (total > kMaxBlockBytes)
        throw InvalidArgument("stream block larger than the format allows");
    raw_total = std::uint32_t(total);
    return table + frames;
}

bool unpack_sections(const std::uint8_t* p, std::uint32_t size, std::uint32_t declared_raw, unsigned count,
                     std::vector<std::string>& out, std::string& why)
{
    if (size < 1 || p[0] != count)
        return why = "unexpected section count", false;
    const std::uint64_t table = 1 + 8ull * count;
    if (size < table)
        return why = "truncated section table", false;
    std::uint64_t stored_total = table, raw_total = 0;
    for (unsigned i = 0; i < count; ++i)
    {
        const std::uint32_t stored = get<std::uint32_t>(p + 1 + 8 * i), raw = get<std::uint32_t>(p + 5 + 8 * i);
        if ((stored == 0) != (raw == 0) || std::uint64_t(raw) > std::uint64_t(stored) * kMaxExpansion)
            return why = "section " + std::to_string(i) + " declares an impossible size", false;
        stored_total += stored;
        raw_total += raw;
    }
    if (stored_total != size || raw_total != declared_raw || raw_total > kMaxBlockBytes)
        return why = "section sizes do not add up to the block's", false;
    out.resize(count);
    const std::uint8_t* frame = p + table;
    for (unsigned i = 0; i < count; ++i)
    {
        const std::uint32_t stored = get<std::uint32_t>(p + 1 + 8 * i), raw = get<std::uint32_t>(p + 5 + 8 * i);
        out[i].clear();
        if (stored > 0)
        {
            const unsigned long long content = ZSTD_getFrameContentSize(frame, stored);
            if (content == ZSTD_CONTENTSIZE_ERROR || content != raw)
                return why = "section " + std::to_string(i) + ": compressed frame does not match its declared size",
                       false;
            out[i].resize(raw);
            // One context per thread, reused: ZSTD_decompress would create
            // and free one per section (measured: a quarter of a fandisk replay).
            thread_local const std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> ctx(ZSTD_createDCtx(),
                                                                                         ZSTD_freeDCtx);
            if (!ctx)
                return why = "out of memory for a zstd context", false;
            const std::size_t got = ZSTD_decompressDCtx(ctx.get(), out[i].data(), raw, frame, stored);
            if (ZSTD_isError(got) || got != raw)
                return why = "section " + std::to_string(i) + ": corrupt compressed data", false;
        }
        frame += stored;
    }
    return true;
}

} // namespace meshres::stream::detail
