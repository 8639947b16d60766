// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Exceptions thrown by the library. Every error about user input names the
/// file and, where known, the line, so the CLI can print
/// `meshres: error: FILE: what is wrong (line N)`.

#include <stdexcept>
#include <string>

namespace meshres {

/// Malformed, unsupported or unreadable input (mesh files, streams).
class InputError : public std::runtime_error
{
public:
    /// \param file  path as given by the user (may be empty for in-memory input)
    /// \param what  what is wrong, lower case, no trailing period
    /// \param line  1-based line number, or 0 when not applicable
    InputError(const std::string& file, const std::string& what, long line = 0)
        : std::runtime_error(format(file, what, line)), file_(file), line_(line)
    {
    }
    const std::string& file() const { return file_; }
    long line() const { return line_; }

private:
    static std::string format(const std::string& file, const std::string& what, long line)
    {
        std::string s = file.empty() ? what : file + ": " + what;
        if (line > 0)
            s += " (line " + std::to_string(line) + ")";
        return s;
    }
    std::string file_;
    long line_;
};

/// Failure to write an output (permissions, disk full, bad path).
class OutputError : public std::runtime_error
{
public:
    using std::runtime_error::runtime_error;
};

/// A precondition on arguments was violated (e.g. negative resolution).
class InvalidArgument : public std::invalid_argument
{
public:
    using std::invalid_argument::invalid_argument;
};

} // namespace meshres
