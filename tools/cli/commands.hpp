// The hrcplan command line as a library, so that tests run it in-process.
#pragma once

#include <CLI/CLI.hpp>

#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan::cli {

/// Exit codes of every command: 0 ok; 1 findings (a property fails, a rule is
/// broken, the job is blocked) or errors in the job or its journal; 2 usage, an
/// unreadable input or an unwritable output; 3 an internal error (a bug, or out
/// of memory).
enum Exit : int { ok = 0, failed = 1, usage = 2, internal = 3 };

/// Runs `hrcplan ARGS...`; writes to out/err, returns the exit code. Never throws.
/// A FILE `-` reads standard input (std::cin, or `in`).
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
        std::istream& in);

/// For a picture or report written to `path`: nullopt when its extension is one
/// of `allowed` (or it has none, as /dev/stdout), else the message to refuse it
/// with: `--gantt g.png: writes SVG only; name the file *.svg`.
std::optional<std::string> wrong_extension(const std::string& option, const std::string& path,
                                           const std::vector<std::string>& allowed);

/// How diagnostics name a file: `<stdin>` for `-`.
std::string display_name(const std::string& path);

/// Levenshtein distance; the candidate nearest to `word` when it is near enough
/// to suggest (a typo, not another word).
std::size_t edit_distance(std::string_view a, std::string_view b);
std::optional<std::string> closest(std::string_view word,
                                   const std::vector<std::string>& candidates);

/// CLI11's message for an option given more often than it takes values, in our words
/// ("--max-failures: given 2 times; it takes one value"); other messages unchanged.
std::string plain_parse_error(const std::string& what);

/// The largest input file (a job, a trace; standard input too) a command reads:
/// 64 MiB. A longer one (or an endless device such as /dev/zero) is refused once
/// that much was read.
inline constexpr std::size_t max_input_bytes = std::size_t{64} << 20;

/// Reads a whole file (`-`: standard input, once); nullopt (and `error` set)
/// when it cannot be read (a directory cannot) or is longer than max_input_bytes.
std::optional<std::string> read_file(const std::string& path, std::string& error);

// Subcommands register themselves on the app and run after parsing.
struct Command {
    CLI::App* app = nullptr; ///< the subcommand, set by its factory
    virtual ~Command() = default;
    virtual int run(std::ostream& out, std::ostream& err) = 0;
};

std::unique_ptr<Command> add_check(CLI::App& app);
std::unique_ptr<Command> add_fmt(CLI::App& app);
std::unique_ptr<Command> add_simulate(CLI::App& app);
std::unique_ptr<Command> add_schedule(CLI::App& app);
std::unique_ptr<Command> add_replay(CLI::App& app);
std::unique_ptr<Command> add_verify(CLI::App& app);
std::unique_ptr<Command> add_export(CLI::App& app);
std::unique_ptr<Command> add_run(CLI::App& app);

} // namespace hrcplan::cli
