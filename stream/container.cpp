// Copyright meshres developers. MIT licence.
// File and block headers, checksums and zstd sections (stream/FORMAT.md).

#include "stream/container.h"

#include "core/error.h"

#include "stream/bits.h"
#include "stream/section_dictionaries.h"
#include "stream/vertex_cells.h"

#include <xxhash.h>
// ZSTD_c_format / ZSTD_d_format (magicless frames) are in the advanced API.
#define ZSTD_STATIC_LINKING_ONLY
#include <zstd.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <span>
#include <stdexcept>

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

std::uint32_t checksum32(const void* a, std::size_t a_size, const void* b, std::size_t b_size)
{
    XXH64_state_t* st = XXH64_createState();
    XXH64_reset(st, 0);
    XXH64_update(st, a, a_size);
    if (b_size)
        XXH64_update(st, b, b_size);
    const std::uint32_t sum = std::uint32_t(XXH64_digest(st));
    XXH64_freeState(st);
    return sum;
}

std::uint32_t file_header_checksum(const std::uint8_t* header)
{
    return checksum32(header, kFileHeaderSize - 4);
}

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
    if (h.records > 0xffffffffu)
        throw InvalidArgument("stream: more refinement records than the format holds (2^32 - 1)");
    put(s, std::uint32_t(h.records));
    for (float v : h.bbox_min)
        put(s, v);
    for (float v : h.bbox_max)
        put(s, v);
    put(s, h.quantization_bits);
    put(s, h.cell_bits);
    put(s, file_header_checksum(reinterpret_cast<const std::uint8_t*>(s.data())));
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
    if (get<std::uint32_t>(b + kFileHeaderSize - 4) != file_header_checksum(b))
        return why = "file header checksum mismatch", false;
    h.version = version;
    h.flags = get<std::uint16_t>(b + 6);
    h.levels = get<std::uint32_t>(b + 8);
    h.blocks = get<std::uint32_t>(b + 12);
    h.records = get<std::uint32_t>(b + 16);
    for (int i = 0; i < 3; ++i)
    {
        h.bbox_min[i] = get<float>(b + 20 + 4 * i);
        h.bbox_max[i] = get<float>(b + 32 + 4 * i);
    }
    h.quantization_bits = b[44];
    h.cell_bits = b[45];
    if ((h.flags & ~(kFlagQuantized | kFlagSplitModes | kFlagKeptByEquation4 | kFlagRightWingOpposite)) != 0 ||
        (h.kept_by_equation4() && !h.quantized()))
        return why = "unsupported stream flags " + std::to_string(h.flags), false;
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(h.bbox_min[i]) || !std::isfinite(h.bbox_max[i]) || h.bbox_min[i] > h.bbox_max[i])
            return why = "bad bounding box in the file header", false;
    if (h.quantized() != (h.quantization_bits != 0) ||
        (h.quantized() && (h.quantization_bits < kMinQuantizationBits || h.quantization_bits > kMaxQuantizationBits)))
        return why = "bad quantization (" + std::to_string(int(h.quantization_bits)) + " bits)", false;
    if (h.cell_bits > detail::VertexCells::kMaxBits || (h.cell_bits > 0 && !h.quantized()) ||
        h.cell_bits > h.quantization_bits)
        return why = "bad cell size (" + std::to_string(int(h.cell_bits)) + " bits)", false;
    if (h.blocks == 0 || h.levels == 0)
        return why = "the stream declares no blocks or no levels", false;
    return true;
}

std::string serialize_block(const BlockHeader& h, const std::string& payload)
{
    if ((h.flags & ~kBlockEndsLevel) != 0)
        throw std::logic_error("serialize_block: unknown block flags");
    if (h.kind == BlockKind::base && (h.items != h.vertices || h.items2 != h.faces))
        throw std::logic_error("serialize_block: a base block's counts are the state's after it");
    std::string s;
    s.push_back(char(kBlockTag | (std::uint8_t(h.kind) << 1) | (h.flags & kBlockEndsLevel)));
    put_varint(s, std::uint16_t(h.level + 1)); // the input's level (0xffff) as 0: one byte
    put_varint(s, payload.size());
    put_varint(s, h.raw_size);
    if (h.kind == BlockKind::refinement)
        put_varint(s, h.items);
    put_varint(s, h.vertices);
    put_varint(s, h.faces);
    put(s, h.resolution);
    put(s, h.error);
    put(s, checksum32(s.data(), s.size(), payload.data(), payload.size()));
    return s + payload;
}

HeaderStatus parse_block_header(const std::uint8_t* b, std::size_t available, BlockHeader& h, std::string& why)
{
    const std::size_t n = std::min(available, kMaxBlockHeaderSize);
    // Out of bytes before the header ends: more may come, unless the bytes
    // already span the longest header.
    auto short_of_bytes = [&] {
        if (n < kMaxBlockHeaderSize)
            return HeaderStatus::incomplete;
        why = "malformed block header";
        return HeaderStatus::invalid;
    };
    if (n == 0)
        return short_of_bytes();
    if ((b[0] & ~0x03) != kBlockTag)
        return why = "bad block tag", HeaderStatus::invalid;
    h.kind = BlockKind((b[0] >> 1) & 1);
    h.flags = b[0] & kBlockEndsLevel;
    ByteCursor c{b + 1, b + n, true};
    auto u32 = [&](std::uint32_t& out) {
        const std::uint64_t v = c.varint();
        out = std::uint32_t(v);
        return v <= 0xffffffffu;
    };
    std::uint32_t level = 0;
    bool fits = u32(level) && level <= 0xffff;
    h.level = std::uint16_t(level - 1);
    fits = u32(h.stored_size) && fits;
    fits = u32(h.raw_size) && fits;
    h.items = h.items2 = 0;
    if (h.kind == BlockKind::refinement)
        fits = u32(h.items) && fits;
    fits = u32(h.vertices) && fits;
    fits = u32(h.faces) && fits;
    if (!c.ok)
        return short_of_bytes();
    if (!fits)
        return why = "block header field out of range", HeaderStatus::invalid;
    if (h.kind == BlockKind::base)
    {
        h.items = h.vertices;
        h.items2 = h.faces;
    }
    const std::size_t at = std::size_t(c.p - b);
    if (n < at + 12)
        return short_of_bytes();
    h.resolution = get<float>(b + at);
    h.error = get<float>(b + at + 4);
    h.header_size = std::uint32_t(at + 12);
    return HeaderStatus::ok;
}

std::uint32_t block_checksum(const std::uint8_t* block, const BlockHeader& h)
{
    return checksum32(block, h.header_size - 4, block + h.header_size, h.stored_size);
}

bool block_checksum_ok(const std::uint8_t* block, const BlockHeader& h)
{
    return block_checksum(block, h) == get<std::uint32_t>(block + h.header_size - 4);
}

std::vector<BlockView> block_views(std::string_view bytes)
{
    std::vector<BlockView> out;
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
    std::string why;
    for (std::size_t off = kFileHeaderSize; off < bytes.size();)
    {
        BlockView v;
        if (parse_block_header(p + off, bytes.size() - off, v.header, why) != HeaderStatus::ok ||
            bytes.size() - off - v.header.header_size < v.header.stored_size)
            break;
        v.at = p + off;
        v.offset = off;
        out.push_back(v);
        off += v.header.header_size + v.header.stored_size;
    }
    return out;
}

namespace {

// Frames carry neither magic nor content size: the section table gives the
// sizes, and each section saves about 6 bytes (on small meshes, 2-4% of a
// stream is frame and table overhead).
void set_frame_format(ZSTD_CCtx* c, int level)
{
    ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(c, ZSTD_c_format, ZSTD_f_zstd1_magicless);
    ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 0);
    ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 0);
    ZSTD_CCtx_setParameter(c, ZSTD_c_dictIDFlag, 0);
}

// Sections this large or larger are compressed without trying their
// dictionary (its tables are a small part of such a frame; compressing every
// section twice made a 1M-triangle sphere's encode 8.74 -> 10.44 s): the
// 14-bit levels of the cylinder, camel and that sphere came out byte for
// byte the same.
constexpr std::size_t kDictionaryBelow = std::size_t(1) << 16;

// The mask after the count byte: bit i of byte i / 8 = section i's frame uses
// the section's dictionary.
unsigned mask_bytes(unsigned count)
{
    return (count + 7) / 8;
}

// Each dictionary's decompression tables, built once per process (a DDict is
// read-only, so threads share them) rather than parsed again for every frame.
const ZSTD_DDict* section_ddict(BlockKind kind, unsigned section)
{
    struct Tables
    {
        ZSTD_DDict* by_section[2][kMaxSections] = {};
        Tables()
        {
            for (const BlockKind k : {BlockKind::base, BlockKind::refinement})
                for (unsigned i = 0; i < section_count(k); ++i)
                    if (const auto d = section_dictionary(k, i); !d.empty())
                        by_section[unsigned(k)][i] = ZSTD_createDDict_byReference(d.data(), d.size());
        }
        ~Tables()
        {
            for (auto& kind : by_section)
                for (ZSTD_DDict* d : kind)
                    ZSTD_freeDDict(d);
        }
        Tables(const Tables&) = delete;
        Tables& operator=(const Tables&) = delete;
    };
    static const Tables tables;
    return tables.by_section[unsigned(kind)][section];
}

} // namespace

std::string pack_sections(BlockKind kind, const std::vector<std::string>& sections, int zstd_level,
                          std::uint32_t& raw_total)
{
    thread_local const std::unique_ptr<ZSTD_CCtx, std::size_t (*)(ZSTD_CCtx*)> ctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
    if (!ctx)
        throw InvalidArgument("zstd: out of memory for a compression context");
    const unsigned count = section_count(kind);
    if (sections.size() != count)
        throw std::logic_error("pack_sections: wrong section count for the block kind");
    std::string mask(mask_bytes(count), '\0'), sizes, frames;
    std::uint64_t total = 0;
    auto compress = [&](const std::string& raw, std::span<const std::uint8_t> dictionary) {
        ZSTD_CCtx_reset(ctx.get(), ZSTD_reset_session_and_parameters);
        set_frame_format(ctx.get(), zstd_level);
        if (!dictionary.empty() && ZSTD_isError(ZSTD_CCtx_loadDictionary_advanced(
                                       ctx.get(), dictionary.data(), dictionary.size(), ZSTD_dlm_byRef, ZSTD_dct_fullDict)))
            throw InvalidArgument("zstd: cannot load a section dictionary");
        std::string packed(ZSTD_compressBound(raw.size()), '\0');
        const std::size_t n = ZSTD_compress2(ctx.get(), packed.data(), packed.size(), raw.data(), raw.size());
        if (ZSTD_isError(n))
            throw InvalidArgument(std::string("zstd: ") + ZSTD_getErrorName(n));
        packed.resize(n);
        return packed;
    };
    for (unsigned i = 0; i < count; ++i)
    {
        const std::string& raw = sections[i];
        if (raw.size() > kMaxBlockBytes)
            throw InvalidArgument("stream block larger than the format allows");
        std::string packed;
        if (!raw.empty())
        {
            packed = compress(raw, {});
            // With the dictionary only when that is smaller: its tables
            // help small sections and can cost a large one a few bytes.
            if (const auto d = section_dictionary(kind, i); !d.empty() && raw.size() < kDictionaryBelow)
                if (std::string with = compress(raw, d); with.size() < packed.size())
                {
                    packed = std::move(with);
                    mask[i / 8] = char(mask[i / 8] | (1 << (i % 8)));
                }
            // Stored as it is (a stored size equal to the raw size says so)
            // when zstd does not shrink it, or shrinks it more than a reader accepts.
            if (packed.size() >= raw.size() || raw.size() > packed.size() * std::size_t(kMaxExpansion))
            {
                packed = raw;
                mask[i / 8] = char(mask[i / 8] & ~(1 << (i % 8)));
            }
        }
        total += raw.size();
        put_varint(sizes, packed.size());
        put_varint(sizes, raw.size());
        frames += packed;
    }
    if (total > kMaxBlockBytes)
        throw InvalidArgument("stream block larger than the format allows");
    raw_total = std::uint32_t(total);
    return char(count) + mask + sizes + frames;
}

bool read_section_table(const std::uint8_t* p, std::uint32_t size, std::uint32_t declared_raw, BlockKind kind,
                        SectionTable& t, std::string& why)
{
    const unsigned count = section_count(kind);
    const unsigned masks = mask_bytes(count);
    if (size < 1 || p[0] != count || count > kMaxSections)
        return why = "unexpected section count", false;
    if (size < 1 + masks)
        return why = "truncated section table", false;
    ByteCursor table{p + 1 + masks, p + size, true};
    std::uint64_t stored_total = 0, raw_total = 0;
    t.count = count;
    for (unsigned i = 0; i < count; ++i)
    {
        const std::uint64_t stored = table.varint(), raw = table.varint();
        if (!table.ok)
            return why = "truncated section table", false;
        if ((stored == 0) != (raw == 0) || stored > raw || raw > kMaxBlockBytes ||
            raw > stored * std::uint64_t(kMaxExpansion))
            return why = "section " + std::to_string(i) + " declares an impossible size", false;
        t.stored[i] = std::uint32_t(stored);
        t.raw[i] = std::uint32_t(raw);
        t.dictionary[i] = (p[1 + i / 8] >> (i % 8)) & 1;
        // Only a zstd frame can use a dictionary, and only one the format has.
        if (t.dictionary[i] && (stored == raw || section_dictionary(kind, i).empty()))
            return why = "section " + std::to_string(i) + " claims a dictionary it cannot use", false;
        stored_total += stored;
        raw_total += raw;
    }
    for (unsigned i = count; i < 8 * masks; ++i)
        if ((p[1 + i / 8] >> (i % 8)) & 1)
            return why = "the section table's dictionary mask names a section the block does not have", false;
    t.table_bytes = std::uint32_t(table.p - p);
    if (t.table_bytes + stored_total != size || raw_total != declared_raw || raw_total > kMaxBlockBytes)
        return why = "section sizes do not add up to the block's", false;
    return true;
}

bool unpack_sections(const std::uint8_t* p, std::uint32_t size, std::uint32_t declared_raw, BlockKind kind,
                     std::vector<std::string>& out, std::string& why)
{
    SectionTable t;
    if (!read_section_table(p, size, declared_raw, kind, t, why))
        return false;
    const unsigned count = t.count;
    out.resize(count);
    const std::uint8_t* frame = p + t.table_bytes;
    for (unsigned i = 0; i < count; ++i)
    {
        const std::size_t stored = t.stored[i], raw = t.raw[i];
        out[i].resize(raw);
        if (stored == raw)
        {
            std::memcpy(out[i].data(), frame, raw);
        }
        else
        {
            // One context per thread, reused: ZSTD_decompress would create
            // and free one per section (measured: a quarter of a fandisk replay).
            thread_local const std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> ctx(ZSTD_createDCtx(),
                                                                                         ZSTD_freeDCtx);
            if (!ctx)
                return why = "out of memory for a zstd context", false;
            ZSTD_DCtx_setParameter(ctx.get(), ZSTD_d_format, ZSTD_f_zstd1_magicless);
            const ZSTD_DDict* dictionary = t.dictionary[i] ? section_ddict(kind, i) : nullptr;
            if (t.dictionary[i] && !dictionary)
                return why = "out of memory for a zstd dictionary", false;
            const std::size_t got = dictionary
                                        ? ZSTD_decompress_usingDDict(ctx.get(), out[i].data(), raw, frame, stored, dictionary)
                                        : ZSTD_decompressDCtx(ctx.get(), out[i].data(), raw, frame, stored);
            if (ZSTD_isError(got) || got != raw)
                return why = "section " + std::to_string(i) + ": corrupt compressed data", false;
        }
        frame += stored;
    }
    return true;
}

} // namespace meshres::stream::detail
