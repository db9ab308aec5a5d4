#include "cli/commands.hpp"

#include <hrcplan/version.hpp>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace hrcplan::cli {

std::optional<std::string> read_file(const std::string& path, std::string& error) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        error = std::strerror(EISDIR);
        return std::nullopt;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        error = std::strerror(errno);
        return std::nullopt;
    }
    // read in pieces into a string (not `ostringstream << rdbuf()`, which swallows
    // std::bad_alloc and returns what fitted: out of memory must be exit 3, not a
    // silently truncated file)
    std::string text;
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0)
        text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (in.bad()) {
        error = "read error";
        return std::nullopt;
    }
    return text;
}

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    CLI::App app{"hrcplan: formally checked task scheduling for human-robot collaboration", "hrcplan"};
    app.require_subcommand(1, 1);
    app.set_version_flag("--version", "hrcplan " HRCPLAN_VERSION);
    std::vector<std::unique_ptr<Command>> commands;
    commands.push_back(add_check(app));
    commands.push_back(add_fmt(app));
    commands.push_back(add_simulate(app));
    commands.push_back(add_schedule(app));
    commands.push_back(add_replay(app));
    commands.push_back(add_verify(app));
    commands.push_back(add_export(app));
    commands.push_back(add_run(app));
    try {
        std::vector<std::string> reversed(args.rbegin(), args.rend());
        app.parse(reversed);
    } catch (const std::bad_alloc&) {
        err << "hrcplan: internal error: out of memory\n";
        return internal;
    } catch (const CLI::CallForHelp&) {
        out << app.help();
        return ok;
    } catch (const CLI::CallForAllHelp&) {
        out << app.help("", CLI::AppFormatMode::All);
        return ok;
    } catch (const CLI::CallForVersion&) {
        out << app.version() << "\n";
        return ok;
    } catch (const CLI::ParseError& e) {
        err << "hrcplan: " << e.what() << "\n";
        if (!app.get_subcommands().empty())
            err << "run 'hrcplan " << app.get_subcommands().front()->get_name() << " --help' for its options\n";
        else
            err << "run 'hrcplan --help' for the commands\n";
        return usage;
    }
    for (auto& cmd : commands)
        if (cmd->app->parsed()) {
            try {
                return cmd->run(out, err);
            } catch (const std::bad_alloc&) {
                err << "hrcplan: internal error: out of memory\n";
                return internal;
            } catch (const std::exception& e) { // a bug, not bad input: say so plainly
                err << "hrcplan: internal error: " << e.what() << "\n";
                return internal;
            }
        }
    return usage;
}

} // namespace hrcplan::cli
