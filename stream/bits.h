// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Byte and bit level coding shared by the stream writer and reader:
/// LEB128 varints, zigzag, and "bucket" coding of integers. A bucket-coded
/// value v is one byte, its bit length b and the bit below its leading one
/// (in a section that zstd compresses: small values dominate, so the byte's
/// distribution is skewed, and so is that bit's, towards 0), followed by its
/// b − 2 bits below those (in a raw bit section: they are close to uniform,
/// nothing would compress them). This is Elias-gamma with an entropy-coded
/// prefix, the usual binarization of prediction residuals (JPEG XL's hybrid
/// integers with one mantissa bit in the token).
/// Readers never run past their end: they set `ok = false` and return 0.

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>

namespace meshres::stream::detail {

inline std::uint64_t zigzag(std::int64_t v) { return (std::uint64_t(v) << 1) ^ std::uint64_t(v >> 63); }
inline std::int64_t unzigzag(std::uint64_t v) { return std::int64_t(v >> 1) ^ -std::int64_t(v & 1); }

inline void put_varint(std::string& s, std::uint64_t v)
{
    while (v >= 0x80)
    {
        s.push_back(char(0x80 | (v & 0x7f)));
        v >>= 7;
    }
    s.push_back(char(v));
}

/// Bits appended least significant first.
class BitWriter
{
public:
    void put(std::uint64_t v, unsigned n) // n <= 56
    {
        acc_ |= v << fill_;
        fill_ += n;
        while (fill_ >= 8)
        {
            bytes_.push_back(char(acc_ & 0xff));
            acc_ >>= 8;
            fill_ -= 8;
        }
    }
    /// The bytes so far, the last partial byte zero-padded; the writer is reset.
    std::string take()
    {
        if (fill_ > 0)
            bytes_.push_back(char(acc_ & 0xff));
        acc_ = 0;
        fill_ = 0;
        return std::move(bytes_);
    }
    bool empty() const { return bytes_.empty() && fill_ == 0; }

private:
    std::string bytes_;
    std::uint64_t acc_ = 0;
    unsigned fill_ = 0;
};

/// Reads what BitWriter wrote.
class BitReader
{
public:
    BitReader() = default;
    BitReader(const std::uint8_t* p, std::size_t n) : p_(p), end_(p + n) {}
    std::uint64_t get(unsigned n) // n <= 56
    {
        if (fill_ < n)
        {
            if (end_ - p_ >= 8)
            {
                // Refill whole bytes at once: up to 63 bits buffered.
                std::uint64_t w;
                std::memcpy(&w, p_, 8);
                acc_ |= w << fill_;
                const unsigned take = (63 - fill_) >> 3;
                p_ += take;
                fill_ += take * 8;
                acc_ &= (std::uint64_t(1) << fill_) - 1;
            }
            else
                while (fill_ < n)
                {
                    if (p_ == end_)
                        return ok = false, 0;
                    acc_ |= std::uint64_t(*p_++) << fill_;
                    fill_ += 8;
                }
        }
        const std::uint64_t v = n == 0 ? 0 : acc_ & ((std::uint64_t(1) << n) - 1);
        acc_ = n >= 64 ? 0 : acc_ >> n;
        fill_ -= n;
        return v;
    }
    bool ok = true;

private:
    const std::uint8_t* p_ = nullptr;
    const std::uint8_t* end_ = nullptr;
    std::uint64_t acc_ = 0;
    unsigned fill_ = 0;
};

/// The largest bucket any field uses: 2^40 bounds every coded value.
inline constexpr unsigned kMaxBucket = 40;

/// The bucket byte of v >= 2: 2 (b − 1) plus the bit below the leading one,
/// b the bit length (0 and 1 are their own bytes).
inline unsigned bucket_token(std::uint64_t v)
{
    const unsigned b = unsigned(std::bit_width(v));
    return 2 * (b - 1) + unsigned((v >> (b - 2)) & 1);
}
/// How many raw bits follow bucket byte t.
inline unsigned bucket_raw_bits(unsigned t) { return t < 2 ? 0 : (t >> 1) - 1; }

inline void put_bucket(std::string& buckets, BitWriter& raw, std::uint64_t v)
{
    const unsigned b = unsigned(std::bit_width(v));
    if (b < 2)
    {
        buckets.push_back(char(b));
        return;
    }
    buckets.push_back(char(bucket_token(v)));
    raw.put(v & ((std::uint64_t(1) << (b - 2)) - 1), b - 2);
}

/// Sequential reader of a byte section.
struct ByteCursor
{
    const std::uint8_t* p = nullptr;
    const std::uint8_t* end = nullptr;
    bool ok = true;

    std::uint8_t u8()
    {
        if (p == end)
            return ok = false, 0;
        return *p++;
    }
    std::uint64_t varint()
    {
        std::uint64_t v = 0;
        for (unsigned shift = 0; shift < 64; shift += 7)
        {
            if (p == end)
                return ok = false, 0;
            const std::uint8_t b = *p++;
            v |= std::uint64_t(b & 0x7f) << shift;
            if (!(b & 0x80))
                return v;
        }
        return ok = false, 0;
    }
    bool at_end() const { return p == end; }
};

/// A bucket-coded value: bucket byte from `buckets`, low bits from `raw`.
/// Bit lengths above `max_bucket` are corrupt.
inline std::uint64_t get_bucket(ByteCursor& buckets, BitReader& raw, unsigned max_bucket)
{
    const unsigned t = buckets.u8();
    if (t < 2)
        return t;
    const unsigned b = (t >> 1) + 1; // the bit length; t & 1 is the bit below the leading one
    if (b > max_bucket)
        return buckets.ok = false, 0;
    return (std::uint64_t(2 | (t & 1)) << (b - 2)) | raw.get(b - 2);
}

} // namespace meshres::stream::detail
