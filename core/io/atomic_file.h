// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Atomic replacement of files: all outputs (meshes, SVG, JSON, streams) are
/// written to a temporary file in the destination directory, flushed to disk
/// and renamed over the destination, so readers never see a half-written
/// file and a failed write leaves the previous file untouched.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace meshres {

/// Files that replace their destinations together (a mesh and its
/// histogram, a .gltf and its .bin, every file of an export). add() writes
/// and flushes each one's temporary next to its destination, with the
/// checks of write_file_atomically(); commit() renames them into place in
/// the order added. A failure before commit(), or destruction without it,
/// removes every temporary and leaves every destination as it was. POSIX
/// has no rename of several files at once: only a rename failing inside
/// commit() (the directory changed under the run) leaves the files before
/// it replaced, and its message names how many.
class OutputFiles
{
public:
    OutputFiles() = default;
    OutputFiles(const OutputFiles&) = delete;
    OutputFiles& operator=(const OutputFiles&) = delete;
    ~OutputFiles(); ///< removes the temporaries of an uncommitted set

    /// Writes the temporary of `path`; returns the bytes written.
    /// \throws OutputError as write_file_atomically(), or when `path` was
    ///         added already (by name or through a link).
    std::uint64_t add(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
    /// add() writing `contents` verbatim.
    std::uint64_t add(const std::filesystem::path& path, std::string_view contents);
    /// Renames every temporary into place. \throws OutputError when a rename fails.
    void commit();

private:
    struct Staged
    {
        std::filesystem::path path, target; ///< as given; its destination (a link's target)
        std::filesystem::path canonical;    ///< of target, to find the same file added twice
        std::string temp;
    };
    std::vector<Staged> staged_;
};

/// Calls `write` with a binary output stream and atomically replaces `path`
/// with what it wrote. The temporary file (`.NAME.tmpXXXXXX` next to `path`)
/// is removed on every failure path, including an exception thrown by
/// `write`, which is rethrown unchanged. A new file gets permissions
/// 0666 & ~umask; a replaced file keeps its permission bits. A symbolic
/// link is written through (its target is replaced, the link stays).
/// Not safe against a crash mid-write leaving the temporary behind.
/// \throws OutputError  `path` is a directory or another file that is not a
///                      regular one (a device, a FIFO, a socket), the
///                      directory does not exist or is not writable, the
///                      stream failed (e.g. disk full) or the rename failed;
///                      the message names `path` and the system's reason.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// Convenience overload writing `contents` verbatim.
/// \throws OutputError  as above.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

} // namespace meshres
