// Every file hrcplan writes as output or replaces (fmt -i, export -o, verify
// --html, check --smt2): written whole or not at all.
#pragma once

#include <string>
#include <string_view>

namespace hrcplan::cli {

/// Writes `text` to `path` so that a failure (a full disk, `ulimit -f`, a
/// read-only directory) leaves the old file as it was: the text goes to a
/// temporary file in the same directory, which is fsynced, given the old file's
/// permissions (or 0666 less the umask), renamed over `path`, and the directory
/// fsynced. A symbolic link is followed (its target is replaced). A path that
/// exists and is not a regular file (/dev/stdout, /dev/null, a FIFO) is written
/// directly. Returns an empty string on success, else the message
/// `cannot write PATH: REASON` (the temporary file removed, never named).
[[nodiscard]] std::string write_output(const std::string& path, std::string_view text);

} // namespace hrcplan::cli
