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
///
/// Refused, with nothing written: a file this command read as an input (the same
/// file, by device and inode, whatever the name: `export a.job -o a.job` would
/// destroy the job), unless `may_replace_input` (fmt -i); a file with no write
/// permission for anyone (root too: `chmod a-w` means "keep it"); a chain of more
/// than 40 symbolic links. A FIFO with no reader is refused, not waited on.
[[nodiscard]] std::string write_output(const std::string& path, std::string_view text,
                                       bool may_replace_input = false);

/// Remembers a file the command reads (read_file does it), so that write_output
/// refuses to replace it. No effect for a path that does not name a file.
void note_input(const std::string& path);
/// Forgets the inputs (at the start of every command).
void clear_inputs();

} // namespace hrcplan::cli
