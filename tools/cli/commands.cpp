#include "cli/commands.hpp"
#include "cli/output_file.hpp"

#include <hrcplan/version.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <string_view>
#include <unistd.h>

namespace hrcplan::cli {

namespace {

// where `-` reads from: std::cin, or what a test passes to run()
thread_local std::istream* standard_input = &std::cin;
thread_local bool standard_input_read = false;

} // namespace

std::optional<std::string> wrong_extension(const std::string& option, const std::string& path,
                                           const std::vector<std::string>& allowed) {
    std::string ext = std::filesystem::path(path).extension().string();
    if (ext.empty())
        return std::nullopt;
    std::string lower = ext.substr(1);
    for (auto& c : lower)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::string names;
    for (const auto& a : allowed) {
        if (lower == a)
            return std::nullopt;
        names += (names.empty() ? "*." : " or *.") + a;
    }
    return option + " " + path + ": " + ext + " is not written here (it writes " + allowed.front() +
           " only); name the file " + names;
}

std::string display_name(const std::string& path) {
    return path == "-" ? "<stdin>" : path;
}

std::optional<std::string> read_file(const std::string& path, std::string& error) {
    static const std::string too_large =
        "longer than 64 MiB (67108864 bytes), the most an input file may have";
    if (path == "-") {
        if (standard_input_read) {
            error = "standard input was already read";
            return std::nullopt;
        }
        standard_input_read = true;
        if (standard_input == &std::cin)
            note_input("-"); // the file redirected to it, if it is one
        std::string text;
        char buf[1 << 16];
        if (standard_input == &std::cin) {
            // the descriptor itself, so that a read error (`check - < dir`: EISDIR,
            // EIO) is one, not an empty job as the stream would make it
            for (;;) {
                ssize_t n = ::read(0, buf, sizeof buf);
                if (n < 0 && errno == EINTR)
                    continue;
                if (n < 0) {
                    error = std::strerror(errno);
                    return std::nullopt;
                }
                if (n == 0)
                    return text;
                text.append(buf, static_cast<std::size_t>(n));
                if (text.size() > max_input_bytes) {
                    error = too_large;
                    return std::nullopt;
                }
            }
        }
        while (standard_input->read(buf, sizeof buf) || standard_input->gcount() > 0) {
            text.append(buf, static_cast<std::size_t>(standard_input->gcount()));
            if (text.size() > max_input_bytes) {
                error = too_large;
                return std::nullopt;
            }
        }
        if (standard_input->bad()) {
            error = "read error";
            return std::nullopt;
        }
        return text;
    }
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
    note_input(path); // an output must not replace it
    // read in pieces into a string (not `ostringstream << rdbuf()`, which swallows
    // std::bad_alloc and returns what fitted: out of memory must be exit 3, not a
    // silently truncated file)
    std::string text;
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
        text.append(buf, static_cast<std::size_t>(in.gcount()));
        if (text.size() > max_input_bytes) {
            error = too_large;
            return std::nullopt;
        }
    }
    if (in.bad()) {
        error = "read error";
        return std::nullopt;
    }
    return text;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            std::size_t up = row[j];
            row[j] =
                std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = up;
        }
    }
    return row[b.size()];
}

std::optional<std::string> closest(std::string_view word,
                                   const std::vector<std::string>& candidates) {
    std::optional<std::string> best;
    std::size_t best_distance = 0;
    for (const auto& c : candidates) {
        std::size_t d = edit_distance(word, c);
        if (!best || d < best_distance) {
            best = c;
            best_distance = d;
        }
    }
    // a suggestion only when it is near: at most 2 edits, and fewer than half the word
    if (!best || best_distance > 2 || best_distance * 2 >= std::max(word.size(), best->size()))
        return std::nullopt;
    return best;
}

// CLI11's words for an option given more often than it takes values, in ours:
// "--max-failures: At Most 1 required but received 2" becomes "--max-failures:
// given 2 times; it takes one value". Other messages pass unchanged.
std::string plain_parse_error(const std::string& what) {
    static const std::regex at_most(R"(^(\S+): At Most 1 required but received (\d+)$)");
    std::smatch m;
    if (std::regex_match(what, m, at_most))
        return m[1].str() + ": given " + m[2].str() + " times; it takes one value";
    return what;
}

namespace {

const char* const exit_codes_footer =
    "Exit codes (every command): 0 ok; 1 findings (a property fails, a rule is broken, the job is "
    "blocked)\n"
    "or errors in the job, its trace or its journal; 2 usage, an unreadable input or an unwritable "
    "output;\n"
    "3 an internal error (a bug, or out of memory). FILE - reads standard input. Diagnostics go "
    "to\n"
    "standard error as FILE:LINE:COLUMN: error|warning: MESSAGE (--json for machines).";

bool looks_like_number(const std::string& s) {
    if (s.size() < 2)
        return false;
    char* end = nullptr;
    std::strtod(s.c_str(), &end);
    return end && *end == '\0';
}

// The first word of `args` that names no command (before the command) or no
// option of its command, with the closest valid one: "unknown command 'chek';
// did you mean 'check'?". nullopt when every word is known.
std::optional<std::string> unknown_word(CLI::App& app, const std::vector<std::string>& args) {
    CLI::App* scope = &app;
    bool command_seen = false;
    auto option_names = [](const CLI::App& a) {
        std::vector<std::string> names;
        for (const CLI::Option* o : a.get_options()) {
            for (const auto& l : o->get_lnames())
                names.push_back("--" + l);
            for (const auto& s : o->get_snames())
                names.push_back("-" + s);
        }
        return names;
    };
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "--")
            break;
        if (a.size() > 1 && a[0] == '-' && !looks_like_number(a)) {
            std::string name = a.substr(0, a.find('='));
            if (name.size() > 2 && name[1] != '-')
                name = name.substr(0, 2); // -j4: the option -j
            if (const CLI::Option* o = scope->get_option_no_throw(name)
                                           ? scope->get_option_no_throw(name)
                                           : app.get_option_no_throw(name)) {
                if (o->get_type_size_max() > 0 && a.find('=') == std::string::npos &&
                    name.size() == a.size())
                    ++i; // its value is not a word to check
                continue;
            }
            std::string where = command_seen
                                    ? "option '" + name + "' of 'hrcplan " + scope->get_name() + "'"
                                    : "option '" + name + "'";
            auto near = closest(name, option_names(*scope));
            return "unknown " + where + (near ? "; did you mean '" + *near + "'?" : "");
        }
        if (!command_seen && (a.empty() || a[0] != '-')) {
            std::vector<std::string> names;
            for (const CLI::App* sub : app.get_subcommands({}))
                names.push_back(sub->get_name());
            CLI::App* sub = nullptr;
            for (CLI::App* s : app.get_subcommands({}))
                if (s->get_name() == a)
                    sub = s;
            if (!sub) {
                auto near = closest(a, names);
                return "unknown command '" + a + "'" +
                       (near ? "; did you mean '" + *near + "'?" : "");
            }
            scope = sub;
            command_seen = true;
        }
    }
    return std::nullopt;
}

} // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
        std::istream& in) {
    std::istream* saved = standard_input;
    bool saved_read = standard_input_read;
    standard_input = &in;
    standard_input_read = false;
    int code = run(args, out, err);
    standard_input = saved;
    standard_input_read = saved_read;
    return code;
}

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    clear_inputs();
    CLI::App app{"hrcplan: formally checked task scheduling for human-robot collaboration",
                 "hrcplan"};
    app.require_subcommand(1, 1);
    app.set_version_flag("--version", "hrcplan " HRCPLAN_VERSION);
    app.footer(exit_codes_footer);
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
        if (auto word = unknown_word(app, args))
            err << "hrcplan: " << *word << "\n";
        else if (args.empty())
            err << "hrcplan: a command is required\n";
        else
            err << "hrcplan: " << plain_parse_error(e.what()) << "\n";
        if (!app.get_subcommands().empty())
            err << "run 'hrcplan " << app.get_subcommands().front()->get_name()
                << " --help' for its options\n";
        else
            err << "run 'hrcplan --help' for the commands\n";
        return usage;
    }
    for (auto& cmd : commands)
        if (cmd->app->parsed()) {
            // every FILE and TRACE named is an input before any is read: `check a.job
            // b.job --smt2 .` must not replace b.job with a.job's query first
            for (const CLI::Option* opt : cmd->app->get_options())
                if (opt->get_positional())
                    for (const std::string& value : opt->results())
                        note_input(value); // `-`: the file on standard input, if any
            // standard output opened by the shell on an input (`fmt a.job 1<>a.job`,
            // `check b.job >> b.job`) would write into the job: refused, nothing run
            if (&out == &std::cout)
                if (auto why = standard_stream_is_input(1); !why.empty()) {
                    err << "hrcplan: " << why << "\n";
                    return usage;
                }
            // standard error on an input (`check bad.job 2>> bad.job`): said on
            // standard output, since a word on standard error would land in the file
            if (&err == &std::cerr)
                if (auto why = standard_stream_is_input(2); !why.empty()) {
                    if (standard_stream_is_input(1).empty())
                        out << "hrcplan: " << why << "\n";
                    return usage;
                }
            try {
                return cmd->run(out, err);
            } catch (const std::bad_alloc&) {
                err << "hrcplan: internal error: out of memory\n";
                return internal;
            } catch (const std::exception& e) { // a bug, not bad input: say so plainly
                err << "hrcplan: internal error: " << e.what() << "\n";
                return internal;
            } catch (...) {
                err << "hrcplan: internal error: an unknown exception\n";
                return internal;
            }
        }
    return usage;
}

} // namespace hrcplan::cli
