// Copyright meshres developers. MIT licence.
// OutputFiles and write_file_atomically: mkstemp in the target directory,
// write through a small fd-backed streambuf (so failures keep their errno),
// fsync, and rename once every file of the set is written.

#include "core/io/atomic_file.h"

#include "core/error.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <ostream>
#include <streambuf>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace meshres {

namespace {

/// Buffered output to a POSIX descriptor that remembers the first errno.
class FdStreambuf : public std::streambuf
{
public:
    explicit FdStreambuf(int fd) : fd_(fd), buffer_(1 << 16) { setp(buffer_.data(), buffer_.data() + buffer_.size()); }
    int error() const { return error_; }
    std::uint64_t written() const { return written_; }

protected:
    int_type overflow(int_type ch) override
    {
        if (!drain())
            return traits_type::eof();
        if (!traits_type::eq_int_type(ch, traits_type::eof())) {
            *pptr() = traits_type::to_char_type(ch);
            pbump(1);
        }
        return traits_type::not_eof(ch);
    }
    int sync() override { return drain() ? 0 : -1; }
    std::streamsize xsputn(const char* s, std::streamsize n) override
    {
        // Large blocks (binary bodies) bypass the buffer.
        if (n >= static_cast<std::streamsize>(buffer_.size())) {
            if (!drain() || !write_all(s, static_cast<std::size_t>(n)))
                return 0;
            return n;
        }
        return std::streambuf::xsputn(s, n);
    }

private:
    bool drain()
    {
        const auto n = static_cast<std::size_t>(pptr() - pbase());
        setp(buffer_.data(), buffer_.data() + buffer_.size());
        return write_all(buffer_.data(), n);
    }
    bool write_all(const char* s, std::size_t n)
    {
        if (error_)
            return false;
        while (n > 0) {
            const ssize_t w = ::write(fd_, s, n);
            if (w < 0) {
                if (errno == EINTR)
                    continue;
                error_ = errno;
                return false;
            }
            s += w;
            n -= static_cast<std::size_t>(w);
            written_ += static_cast<std::uint64_t>(w);
        }
        return true;
    }

    int fd_;
    std::vector<char> buffer_;
    int error_ = 0;
    std::uint64_t written_ = 0;
};

/// The process umask, read without changing it (umask(2) cannot query
/// atomically, and other threads may be creating files).
mode_t current_umask()
{
    std::ifstream status("/proc/self/status");
    std::string key;
    while (status >> key) {
        if (key == "Umask:") {
            std::string value;
            status >> value;
            return static_cast<mode_t>(std::stoul(value, nullptr, 8));
        }
    }
    return 022;
}

std::string describe(const std::filesystem::path& path) { return path.string(); }

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, int err)
{
    throw OutputError("cannot write " + describe(path) + ": " + what + (err ? std::string(": ") + std::strerror(err) : ""));
}

} // namespace

OutputFiles::~OutputFiles()
{
    for (const Staged& f : staged_)
        ::unlink(f.temp.c_str());
}

std::uint64_t OutputFiles::add(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write)
{
    if (path.empty() || !path.has_filename())
        throw OutputError("cannot write '" + describe(path) + "': not a file name");
    // A symbolic link is written through: its target is replaced, the link
    // stays (replacing the link would cut it).
    std::filesystem::path target = path;
    struct stat link {};
    if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
        std::error_code ec;
        target = std::filesystem::weakly_canonical(path, ec);
        if (ec)
            fail(path, "cannot resolve the symbolic link", ec.value());
    }
    const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
    struct stat dst {};
    if (::stat(dir.c_str(), &dst) != 0)
        fail(path, "directory " + dir.string() + " is not accessible", errno);
    if (!S_ISDIR(dst.st_mode))
        fail(path, dir.string() + " is not a directory", 0);
    std::error_code ec;
    std::filesystem::path canonical = std::filesystem::weakly_canonical(target, ec);
    if (ec)
        canonical = target;
    for (const Staged& f : staged_)
        if (f.canonical == canonical)
            fail(path, "it is also " + describe(f.path) + ", an output of the same run", 0);

    // Keep the permissions of a file being replaced; new files get the usual 0666 & ~umask.
    mode_t mode = 0666 & ~current_umask();
    struct stat existing {};
    if (::stat(target.c_str(), &existing) == 0) {
        if (S_ISDIR(existing.st_mode))
            fail(path, "it is a directory", 0);
        // A rename would put a regular file in place of a device (as root,
        // of /dev/null itself), a FIFO or a socket.
        if (!S_ISREG(existing.st_mode))
            fail(path, "it exists and is not a regular file (a device, a FIFO or a socket)", 0);
        mode = existing.st_mode & 07777;
    }

    // Built with append: GCC 12 gives a false -Wrestrict for "." + string.
    std::string temp_name(1, '.');
    temp_name.append(target.filename().string()).append(".tmpXXXXXX");
    std::string temp = (dir / temp_name).string();
    const int fd = ::mkstemp(temp.data());
    if (fd < 0)
        fail(path, "cannot create a temporary file in " + dir.string(), errno);

    auto discard = [&] {
        ::close(fd);
        ::unlink(temp.c_str());
    };
    int err = 0;
    std::uint64_t bytes = 0;
    try {
        FdStreambuf buf(fd);
        std::ostream os(&buf);
        os.exceptions(std::ios::goodbit); // report through the state, not exceptions
        write(os);
        os.flush();
        if (!os)
            err = buf.error() ? buf.error() : EIO;
        bytes = buf.written();
    } catch (...) {
        discard();
        throw;
    }
    if (err) {
        discard();
        fail(path, "write failed", err);
    }
    if (::fchmod(fd, mode) != 0 || ::fsync(fd) != 0) {
        err = errno;
        discard();
        fail(path, "cannot flush the temporary file", err);
    }
    if (::close(fd) != 0) {
        err = errno;
        ::unlink(temp.c_str());
        fail(path, "cannot close the temporary file", err);
    }
    staged_.push_back({path, target, std::move(canonical), std::move(temp)});
    return bytes;
}

std::uint64_t OutputFiles::add(const std::filesystem::path& path, std::string_view contents)
{
    return add(path, [contents](std::ostream& os) { os.write(contents.data(), static_cast<std::streamsize>(contents.size())); });
}

void OutputFiles::commit()
{
    std::vector<Staged> staged = std::move(staged_);
    staged_.clear();
    for (std::size_t i = 0; i < staged.size(); ++i) {
        if (::rename(staged[i].temp.c_str(), staged[i].target.c_str()) != 0) {
            const int err = errno;
            for (std::size_t j = i; j < staged.size(); ++j)
                ::unlink(staged[j].temp.c_str());
            fail(staged[i].path,
                 "cannot rename the temporary file into place" +
                     (i ? " (" + std::to_string(i) + " earlier file" + (i == 1 ? " was" : "s were") + " replaced)"
                        : std::string()),
                 err);
        }
    }
    // Make the renames durable; failure here does not undo the writes.
    std::vector<std::filesystem::path> synced;
    for (const Staged& f : staged) {
        const std::filesystem::path dir = f.target.has_parent_path() ? f.target.parent_path() : ".";
        if (std::find(synced.begin(), synced.end(), dir) != synced.end())
            continue;
        synced.push_back(dir);
        const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dfd >= 0) {
            (void)::fsync(dfd);
            ::close(dfd);
        }
    }
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write)
{
    OutputFiles files;
    files.add(path, write);
    files.commit();
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents)
{
    write_file_atomically(path, [contents](std::ostream& os) { os.write(contents.data(), static_cast<std::streamsize>(contents.size())); });
}

} // namespace meshres
