// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Atomic replacement of files: all outputs (meshes, SVG, JSON, streams) are
/// written to a temporary file in the destination directory, flushed to disk
/// and renamed over the destination, so readers never see a half-written
/// file and a failed write leaves the previous file untouched.

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace meshres {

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
