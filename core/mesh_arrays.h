// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The allocator of a mesh's element arrays (SurfaceMesh, the stream
/// reader's grid): arrays of millions of elements, walked at random by ring
/// traversals and grown a chunk at a time.

#include <cstddef>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace meshres::detail {

/// Allocations at least this large are aligned to 2 MiB and, on Linux,
/// advised as transparent huge pages (madvise MADV_HUGEPAGE; a no-op where
/// THP is off, and what it already is where THP is always on). Fresh 4 KiB
/// pages cost a fault each, and ring walks over tens of megabytes miss the
/// TLB: replaying the 14-bit stream of a 1M-triangle sphere took 55,700
/// page faults and 1.12 s in a fresh process, 5,600 and 0.66 s with huge
/// pages (median of 9 alternating runs, glibc.malloc.hugetlb=1).
inline constexpr std::size_t kHugePageBytes = std::size_t(2) << 20;

/// Memory for `bytes` bytes: huge-page aligned and advised from
/// kHugePageBytes up, else ::operator new. \throws std::bad_alloc
void* allocate_mesh_array(std::size_t bytes, std::size_t alignment);
/// Frees what allocate_mesh_array(bytes, alignment) returned.
void free_mesh_array(void* p, std::size_t bytes, std::size_t alignment) noexcept;

/// std::allocator for mesh arrays: large ones as allocate_mesh_array()
/// gives them, and value-initialisation (vector::resize) leaves a trivial
/// element unwritten: the mesh grows its halfedge and face arrays a chunk
/// at a time and writes every element before use, so zeroing the chunk
/// first was wasted (about 3% of a replay's instructions, in memset).
template <class T>
struct MeshArrayAllocator
{
    using value_type = T;
    MeshArrayAllocator() = default;
    template <class U> MeshArrayAllocator(const MeshArrayAllocator<U>&) noexcept {}

    T* allocate(std::size_t n)
    {
        if (n > std::size_t(-1) / sizeof(T))
            throw std::bad_array_new_length();
        return static_cast<T*>(allocate_mesh_array(n * sizeof(T), alignof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { free_mesh_array(p, n * sizeof(T), alignof(T)); }

    template <class U> void construct(U* p) noexcept(noexcept(U())) { ::new (static_cast<void*>(p)) U; }
    template <class U, class... A> void construct(U* p, A&&... a)
    {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }

    template <class U> friend bool operator==(const MeshArrayAllocator&, const MeshArrayAllocator<U>&) noexcept
    {
        return true;
    }
};

/// A mesh element array.
template <class T> using MeshArray = std::vector<T, MeshArrayAllocator<T>>;

} // namespace meshres::detail
