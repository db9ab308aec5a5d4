// The hrcplan command line as a library, so that tests run it in-process.
#pragma once

#include <CLI/CLI.hpp>

#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

/// Exit codes of every command: 0 ok; 1 findings (a property fails, a rule is
/// broken, the job is blocked) or errors in the job or its journal; 2 usage, an
/// unreadable input or an unwritable output; 3 an internal error (a bug, or out
/// of memory).
enum Exit : int { ok = 0, failed = 1, usage = 2, internal = 3 };

/// Runs `hrcplan ARGS...`; writes to out/err, returns the exit code. Never throws.
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

/// Reads a whole file; nullopt (and `error` set) when it cannot be read (a
/// directory cannot).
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
