// hrcplan fmt FILE: the canonical text of a job.
#include "cli/commands.hpp"
#include "cli/output_file.hpp"
#include "cli/report.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/print.hpp>

#include <fstream>
#include <ostream>
#include <sys/stat.h>

namespace hrcplan::cli {

namespace {

struct Fmt : Command {
    std::string file;
    bool check = false;
    bool in_place = false;

    int run(std::ostream& out, std::ostream& err) override {
        // before it is read: a FIFO would be read, then waited on for a writer
        if (struct stat st{};
            in_place && file != "-" && ::stat(file.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
            err << "hrcplan: fmt --in-place: " << file
                << " is not a regular file, and cannot be rewritten\n";
            return usage;
        }
        LoadedJob loaded = load_job(file, err);
        if (!loaded.job)
            return loaded.exit;
        if (in_place && file == "-") {
            err << "hrcplan: fmt --in-place: standard input cannot be rewritten\n";
            return usage;
        }
        std::string canonical = print(*loaded.job);
        if (check) {
            if (canonical == loaded.text)
                return ok;
            err << display_name(file) << ": not in canonical form (run 'hrcplan fmt " << file
                << "' to see it)\n";
            return failed;
        }
        if (in_place) {
            if (canonical != loaded.text) {
                // never truncated in place: a full disk keeps the old text
                if (auto why = write_output(file, canonical, true); !why.empty()) {
                    err << "hrcplan: " << why << "\n";
                    return usage;
                }
            }
            return ok;
        }
        out << canonical;
        return ok;
    }
};

} // namespace

std::unique_ptr<Command> add_fmt(CLI::App& app) {
    auto cmd = std::make_unique<Fmt>();
    cmd->app = app.add_subcommand("fmt", "Print a job file in canonical form");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    auto* c =
        cmd->app->add_flag("--check", cmd->check, "exit 1 when the file is not in canonical form");
    cmd->app->add_flag("-i,--in-place", cmd->in_place, "rewrite the file in canonical form")
        ->excludes(c);
    return cmd;
}

} // namespace hrcplan::cli
