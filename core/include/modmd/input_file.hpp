#pragma once
// Input files (scenes, from-file configurations) are read only when they are regular files: a
// FIFO would block the reader until some other process writes to it, a device such as
// /dev/zero never ends, a directory has no content to parse. The check uses stat() (never
// open()), so it returns at once whatever the path is.
#include <cstddef>
#include <filesystem>
#include <string>

namespace modmd {

// Why `file` cannot be read as an input ("" if it can): it does not exist or cannot be
// examined (the system's reason), or, after following symbolic links, it is not a regular file
// ("is a FIFO (named pipe), not a regular file").
std::string input_file_problem(const std::filesystem::path& file);

// "cannot open 'FILE' (relative to the working directory DIR): WHY", the working directory
// named for a relative path: what a reader says when an input cannot be opened.
std::string cannot_open_message(const std::filesystem::path& file, const std::string& why);

// The whole content of a regular file of at most `max_bytes` bytes. Throws std::runtime_error
// with the reason (input_file_problem, "is N bytes long; the limit is M bytes", a read error)
// before reading anything it would refuse; the file is opened without blocking, so a path that
// turns into a FIFO after the check is refused as well.
std::string read_input_file(const std::filesystem::path& file, std::size_t max_bytes);

}  // namespace modmd
