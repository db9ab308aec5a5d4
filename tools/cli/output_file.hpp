// Every file hrcplan writes as output or replaces (fmt -i, export -o, verify
// --html, check --smt2): written whole or not at all.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hrcplan::cli {

/// Writes `text` to `path` so that a failure (a full disk, `ulimit -f`, a
/// read-only directory) leaves the old file as it was: the text goes to a
/// temporary file in the same directory (`.NAME.hrcplan-XXXXXX`), which is
/// fsynced, given the old file's owner and group (where the user may: root may)
/// and permissions (or 0666 less the umask), renamed over `path`, and the
/// directory fsynced. A SIGINT, SIGTERM, SIGHUP or SIGQUIT meanwhile removes
/// the temporary file before it ends hrcplan: the file is old or new, nothing is
/// left behind (SIGKILL can leave one; the name above says whose it is). A symbolic link is
/// followed (its target is replaced). A path that exists and is not a regular file (/dev/stdout,
/// /dev/null, a FIFO) is written directly. Returns an empty string on success, else the message
/// `cannot write PATH: REASON` (the temporary file removed, never named).
///
/// Refused, with nothing written: a file this command read as an input (the same
/// file, by device and inode, whatever the name: `export a.job -o a.job` would
/// destroy the job), unless `may_replace_input` (fmt -i); a file with no write
/// permission for anyone (root too: `chmod a-w` means "keep it"); a chain of more
/// than 40 symbolic links. A FIFO with no reader is refused, not waited on.
[[nodiscard]] std::string write_output(const std::string& path, std::string_view text,
                                       bool may_replace_input = false);

/// Several files as one: every text written to its temporary file (a device or
/// FIFO opened) before any file is replaced, so that a refusal, a full disk or a
/// FIFO nobody reads leaves every file as it was (check --smt2 DIR). Returns the
/// messages, empty when all were written. (Only a failing rename, after all were
/// written, can leave some replaced.)
[[nodiscard]] std::vector<std::string>
write_outputs(const std::vector<std::pair<std::string, std::string>>& files);

/// Remembers a file the command reads (read_file does it), so that write_output
/// refuses to replace it. No effect for a path that does not name a file.
void note_input(const std::string& path);
/// Empty, or why standard output or error (descriptor `fd`, 1 or 2) must not be
/// written: it is a regular file this command noted as an input (the shell opened
/// it with `1<>`, `>>` or `2>>`, which do not truncate it).
[[nodiscard]] std::string standard_stream_is_input(int fd);
/// Forgets the inputs (at the start of every command).
void clear_inputs();

} // namespace hrcplan::cli
