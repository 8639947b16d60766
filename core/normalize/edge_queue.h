// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Indexed d-ary min-heap over edge indices with O(log n) insert, update and
/// removal. Keys are (primary, secondary) with the edge index as the final
/// tie-break, so the pop order — and the normalizer's output — is
/// deterministic. The normalizer uses arity 8, chosen by measurement
/// (tools/bench/bench_edge_queue, and bench_normalize on the 1M-triangle
/// sphere: arity 8 2.67 s vs arity 4 2.83 s, median of 3, same output); a
/// shallower tree wins because pops dominate and 8 keys of 12 bytes span
/// two cache lines.

#include "core/geometry/float_store.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace meshres {

struct EdgeKey
{
    /// W·C (the paper's ordering, §2.5), as a float so that an entry stays at
    /// 12 bytes. Where W·C is below float's normal range (W underflows for
    /// an edge more than about 9 LD from L0), it is stored as ln(W·C), a
    /// negative number, so such edges still go in the order of W·C; C = 0 is
    /// −inf. make() is the one place that builds a key.
    float primary;
    /// W alone, encoded the same way: among equal W·C, the length furthest
    /// from L0 first.
    float secondary;
    std::uint32_t edge;

    /// The key of `edge` with shape change `c` ≥ 0 and edge-length weight
    /// W = exp(log_w), log_w ≤ 0 (equation 6 in log form: log_w = −d²).
    static EdgeKey make(double log_w, double c, std::uint32_t edge)
    {
        constexpr double kMinNormal = double(std::numeric_limits<float>::min());
        // A logarithm below float's range (an LD of 1e-30 makes log_w -1e60)
        // would be undefined to convert: it is held at the lowest float.
        auto as_float = [](double x) { return stored_float(std::max(x, double(std::numeric_limits<float>::lowest()))); };
        const double w = std::exp(log_w);
        const double wc = w * c;
        EdgeKey k;
        if (wc >= kMinNormal)
            k.primary = stored_float(wc);
        else
            k.primary = c > 0 ? as_float(log_w + std::log(c)) : -std::numeric_limits<float>::infinity();
        k.secondary = w >= kMinNormal ? stored_float(w) : as_float(log_w);
        k.edge = edge;
        return k;
    }

    /// W·C as a number again: the logged keys are below 1.2e-38, taken as 0.
    double product() const { return primary > 0 ? double(primary) : 0.0; }

    friend bool operator<(const EdgeKey& a, const EdgeKey& b)
    {
        if (a.primary != b.primary)
            return a.primary < b.primary;
        if (a.secondary != b.secondary)
            return a.secondary < b.secondary;
        return a.edge < b.edge;
    }
};

template <unsigned Arity = 8>
class IndexedEdgeHeap
{
public:
    static constexpr std::uint32_t npos = 0xffffffffu;

    bool empty() const { return heap_.empty(); }
    std::size_t size() const { return heap_.size(); }
    bool contains(std::uint32_t e) const { return e < pos_.size() && pos_[e] != npos; }

    /// Inserts edge `key.edge` or changes its key.
    void push_or_update(const EdgeKey& key)
    {
        if (key.edge >= pos_.size())
            pos_.resize(std::size_t(key.edge) + 1 + pos_.size() / 2, npos);
        std::uint32_t i = pos_[key.edge];
        if (i == npos)
        {
            i = static_cast<std::uint32_t>(heap_.size());
            heap_.push_back(key);
            pos_[key.edge] = i;
            sift_up(i);
            return;
        }
        const bool up = key < heap_[i];
        heap_[i] = key;
        if (up)
            sift_up(i);
        else
            sift_down(i);
    }

    void remove(std::uint32_t e)
    {
        if (!contains(e))
            return;
        const std::uint32_t i = pos_[e];
        pos_[e] = npos;
        const EdgeKey last = heap_.back();
        heap_.pop_back();
        if (i == heap_.size())
            return;
        const bool up = last < heap_[i];
        heap_[i] = last;
        pos_[last.edge] = i;
        if (up)
            sift_up(i);
        else
            sift_down(i);
    }

    const EdgeKey& top() const { return heap_.front(); }

    EdgeKey pop()
    {
        const EdgeKey k = heap_.front();
        remove(k.edge);
        return k;
    }

    void reserve(std::size_t n)
    {
        heap_.reserve(n);
        if (pos_.size() < n)
            pos_.resize(n, npos); // grown once here, not by 1.5x steps while filling
    }

private:
    void sift_up(std::uint32_t i)
    {
        const EdgeKey k = heap_[i];
        while (i > 0)
        {
            const std::uint32_t p = (i - 1) / Arity;
            if (!(k < heap_[p]))
                break;
            heap_[i] = heap_[p];
            pos_[heap_[i].edge] = i;
            i = p;
        }
        heap_[i] = k;
        pos_[k.edge] = i;
    }
    void sift_down(std::uint32_t i)
    {
        const EdgeKey k = heap_[i];
        const std::size_t n = heap_.size();
        for (;;)
        {
            const std::size_t first = std::size_t(i) * Arity + 1;
            if (first >= n)
                break;
            std::size_t best = first;
            const std::size_t last = std::min(first + Arity, n);
            for (std::size_t c = first + 1; c < last; ++c)
                if (heap_[c] < heap_[best])
                    best = c;
            if (!(heap_[best] < k))
                break;
            heap_[i] = heap_[best];
            pos_[heap_[i].edge] = i;
            i = static_cast<std::uint32_t>(best);
        }
        heap_[i] = k;
        pos_[k.edge] = i;
    }

    std::vector<EdgeKey> heap_;
    std::vector<std::uint32_t> pos_;
};

} // namespace meshres
