#include "cli/commands.hpp"

#include <hrcplan/version.hpp>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

namespace hrcplan::cli {

std::optional<std::string> read_file(const std::string& path, std::string& error) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        error = std::strerror(errno);
        return std::nullopt;
    }
    std::ostringstream buf;
    buf << in.rdbuf();
    if (in.bad()) {
        error = "read error";
        return std::nullopt;
    }
    return std::move(buf).str();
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
            } catch (const std::exception& e) { // a bug, not bad input: say so plainly
                err << "hrcplan: internal error: " << e.what() << "\n";
                return failed;
            }
        }
    return usage;
}

} // namespace hrcplan::cli
