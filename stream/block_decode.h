// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Block decoding shared by the incremental Decoder and the Replayer.

#include "stream/container.h"
#include "stream/replay_mesh.h"
#include "stream/stream.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace meshres::stream::detail {

/// Opens a stream file for reading.
/// \throws InputError naming `path` when it cannot be opened or is not a
/// regular file (a directory, a device such as /dev/zero, a FIFO): a reader
/// must not wait on, or read without end from, what is not a file.
std::ifstream open_stream_file(const std::filesystem::path& path);

StreamInfo stream_info(const FileHeader& header);
/// How the stream's records are coded (ReplayMesh::reset, RecordDecoder::open).
RecordCoding record_coding(const StreamInfo& info);
BlockInfo block_info(const BlockHeader& header, std::uint64_t offset, std::uint64_t first_record);

/// Whether `mesh` has the vertex and face counts `block`'s header gives for
/// the state after it; false with `why` naming both when it does not (a
/// crafted stream whose checksums verify: the index would mislead a reader).
bool counts_match(const BlockInfo& block, const ReplayMesh& mesh, std::string& why);

/// The error for bytes after a stream's last block, which ends at byte
/// `end`: `count` of them (0: some, not yet counted).
std::string trailing_bytes_error(std::uint64_t end, std::uint64_t count);

/// Decodes a base block (checksum already verified) into `mesh`.
/// \returns false with `why` when it is malformed.
bool decode_base_block(const BlockHeader& header, const std::uint8_t* payload, const StreamInfo& info,
                       std::vector<std::string>& sections, ReplayMesh& mesh, std::string& why);

} // namespace meshres::stream::detail
