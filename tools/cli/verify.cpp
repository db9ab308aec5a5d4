// hrcplan verify FILE: for every scenario of the declared space and every pattern
// of up to K failures, the properties I1-I7 hold, by the core's own explorer and
// by SPIN on the exported Promela model; they must agree. Also the job's single
// points of failure.
#include "cli/commands.hpp"
#include "cli/digest.hpp"
#include "cli/output_file.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"
#include "cli/verify_report.hpp"
#include "cli/verify_text.hpp"

#include <hrcplan/verify/distributed.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>

#if HRCPLAN_HAVE_MPI
#include "mpi_exchange.hpp"
#endif

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <ostream>
#include <regex>
#include <sstream>
#include <unistd.h>

namespace hrcplan::cli {

namespace {

// "512M", "4G", "1.5G", "100000000" (bytes)
// "512M", "2G", "1.5G", "4000000000B": digits, a decimal point, one unit (B for
// bytes: a bare `16` meant 16 bytes, and stopped every search at once), nothing
// else (no sign, spaces, exponent or hex: `0x10` was read as 16 bytes)
std::optional<std::size_t> parse_size(const std::string& text) {
    static const std::regex form(R"(([0-9]{1,13})(\.[0-9]{1,9})?([kKMGT]B?|B))");
    std::smatch m;
    if (!std::regex_match(text, m, form))
        return std::nullopt;
    double v = std::stod(m[1].str() + m[2].str());
    const std::string unit = m[3].str();
    double scale = 1;
    if (!unit.empty())
        switch (unit[0]) {
        case 'k':
        case 'K':
            scale = 1e3;
            break;
        case 'M':
            scale = 1e6;
            break;
        case 'G':
            scale = 1e9;
            break;
        case 'T':
            scale = 1e12;
            break;
        default:
            break;
        }
    if (v * scale < 1 || v * scale > 1e18)
        return std::nullopt;
    return static_cast<std::size_t>(v * scale);
}

// "90", "90s", "10m", "1.5h" (seconds when no unit): digits, a decimal point,
// one unit, nothing else (no sign, no spaces, no exponent, no hex)
std::optional<double> parse_duration(const std::string& text) {
    static const std::regex form(R"(([0-9]{1,9})(\.[0-9]{1,9})?(s|m|min|h)?)");
    std::smatch m;
    if (!std::regex_match(text, m, form))
        return std::nullopt;
    const double v = std::stod(m[1].str() + m[2].str());
    const std::string unit = m[3].str();
    const double scale = unit == "m" || unit == "min" ? 60 : unit == "h" ? 3600 : 1;
    if (!(v > 0) || v * scale > 1e9)
        return std::nullopt;
    return v * scale;
}

// The progress line of long searches, on stderr, about once a second: the
// searches running now, their states and speed, and how many scenarios are done.
class Progress {
  public:
    Progress(std::ostream& err, bool on, std::size_t scenarios)
        : err_(err), on_(on), total_(scenarios), tty_(&err == &std::cerr && isatty(2)) {}
    void update(std::size_t i, const std::string& scenario, const verify::ExploreProgress& p) {
        if (!on_)
            return;
        std::lock_guard lock(mutex_);
        running_[i] = {scenario, p};
        const auto now = std::chrono::steady_clock::now();
        if (now - last_ < std::chrono::milliseconds(900))
            return;
        last_ = now;
        std::size_t states = 0;
        double rate = 0;
        std::size_t depth = 0, resident = 0;
        for (const auto& [k, v] : running_) {
            states += v.second.states;
            rate +=
                v.second.seconds > 0 ? static_cast<double>(v.second.states) / v.second.seconds : 0;
            depth = std::max(depth, v.second.depth);
            resident = std::max(resident, v.second.resident_bytes);
        }
        std::ostringstream line;
        line << "hrcplan verify: " << done_ << "/" << total_ << " scenarios done; searching "
             << (running_.size() == 1 ? running_.begin()->second.first
                                      : std::to_string(running_.size()) + " scenarios")
             << ": " << states << " states, " << static_cast<std::size_t>(rate)
             << " states/s, depth " << depth << ", " << (resident + 500'000) / 1'000'000
             << " MB resident";
        if (tty_)
            err_ << "\r" << line.str() << "\033[K" << std::flush;
        else
            err_ << line.str() << "\n" << std::flush;
        printed_ = true;
    }
    void done(std::size_t i) {
        std::lock_guard lock(mutex_);
        running_.erase(i);
        ++done_;
    }
    void finish() {
        if (printed_ && tty_)
            err_ << "\r\033[K" << std::flush;
    }

  private:
    std::ostream& err_;
    bool on_;
    std::size_t total_, done_ = 0;
    bool tty_, printed_ = false;
    std::mutex mutex_;
    std::chrono::steady_clock::time_point last_{};
    std::map<std::size_t, std::pair<std::string, verify::ExploreProgress>> running_;
};

struct Verify : Command {
    std::string file;
    std::string engine = "both";
    int max_failures = 2;
    bool json = false, strict = false, no_loss = false;
    ScenarioOptions only;
    std::string work_dir, html;
    bool compact = false, no_reduction = false, no_progress = false, spin_bitstate = false;
    unsigned threads = 0;
    std::string max_memory, max_time, spin_budget;
    CLI::Option* max_memory_option = nullptr;
    CLI::Option* max_time_option = nullptr; ///< given at all (even as "")
    bool mpi = false;
    verify::Exchange* group = nullptr; ///< --mpi: the processes of this search

    int run(std::ostream& out, std::ostream& err) override {
        if (!mpi)
            return verify(out, err);
#if HRCPLAN_HAVE_MPI
        if (engine != "explore") {
            err << "hrcplan: --mpi spreads the explorer's search: add --engine explore\n";
            return usage;
        }
        verify::MpiSession session;
        auto world = verify::mpi_exchange();
        group = world.get();
        if (world->rank() == 0)
            return verify(out, err);
        // the other processes search their part and say nothing: rank 0 reports
        std::ostringstream quiet_out, quiet_err;
        html.clear();
        return verify(quiet_out, quiet_err);
#else
        err << "hrcplan: --mpi: this hrcplan was built without Open MPI (tools/setup.sh installs "
               "libopenmpi-dev and openmpi-bin; then rebuild)\n";
        return usage;
#endif
    }

    // the flags verify ran with, for the review page
    std::string flags() const {
        std::string f = "--engine " + engine + " --max-failures " + std::to_string(max_failures) +
                        (no_loss ? " --no-actor-loss" : "") + (strict ? " --strict" : "") +
                        (compact ? " --compact" : "") + (no_reduction ? " --no-reduction" : "") +
                        (spin_bitstate ? " --spin-bitstate" : "") + (mpi ? " --mpi" : "");
        for (const auto& l : only.levels)
            f += " --level " + l;
        for (const auto& w : only.without)
            f += " --without " + w;
        return f;
    }

    int verify(std::ostream& out, std::ostream& err) {
        if (!html.empty())
            if (auto why = wrong_extension("--html", html, {"html", "htm"})) {
                err << "hrcplan: " << *why << "\n";
                return usage;
            }
        LoadedJob loaded = load_job(file, err, json ? &out : nullptr);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        verify::VerifyOptions o;
        if (!only.levels.empty() || !only.without.empty()) {
            auto s = only.scenario(job);
            if (!s.ok()) {
                err << "hrcplan: " << s.error().message << "\n";
                return usage;
            }
            o.scenarios.push_back(s.value());
        } else {
            o.scenarios = scenario_space(job, o.max_scenarios);
            if (o.scenarios.empty()) {
                err << "hrcplan: the scenario space is too large to enumerate; choose one with "
                       "--level/--without\n";
                return usage;
            }
        }
        o.explore = engine == "both" || engine == "explore";
        o.spin = engine == "both" || engine == "spin";
        if (o.spin)
            if (auto missing = verify::spin_missing()) {
                err << "hrcplan: " << *missing << "; or choose --engine explore\n";
                return usage;
            }
        if (max_memory_option && max_memory_option->count() > 0) {
            auto bytes = parse_size(max_memory);
            if (!bytes) {
                err << "hrcplan: --max-memory \"" << max_memory.substr(0, 40)
                    << "\": expected a size such as 512M or 4G (decimal digits, then one unit: B, "
                       "K, "
                       "M, G or T)\n";
                return usage;
            }
            o.max_memory = *bytes;
        }
        if (max_time_option && max_time_option->count() > 0) {
            auto seconds = parse_duration(max_time);
            if (!seconds) {
                err << "hrcplan: --max-time " << max_time
                    << ": expected a duration such as 90s, 10m or 2h\n";
                return usage;
            }
            o.max_seconds = *seconds;
        }
        if (app->count("--spin-budget") > 0) {
            // "50x": times the explorer's wall time (at least 120 s); "90s", "10m":
            // fixed; "none": no budget
            std::optional<double> factor;
            if (spin_budget == "none") {
                o.spin_budget_factor = 0;
                o.spin_budget_seconds = 0;
            } else if (spin_budget.size() > 1 && spin_budget.back() == 'x' &&
                       (factor = parse_duration(spin_budget.substr(0, spin_budget.size() - 1))) &&
                       spin_budget.find_first_not_of("0123456789.x") == std::string::npos) {
                o.spin_budget_factor = *factor;
                o.spin_budget_seconds = 0;
            } else if (auto seconds = parse_duration(spin_budget); seconds && *seconds > 0) {
                o.spin_budget_seconds = *seconds;
            } else {
                err << "hrcplan: --spin-budget " << spin_budget
                    << ": expected a factor of the explorer's time such as 50x, a duration "
                       "such as 90s or 10m, or none\n";
                return usage;
            }
        }
        o.max_failures = max_failures;
        o.actor_loss = !no_loss;
        o.compact = compact;
        o.symmetry = !no_reduction;
        o.dead_tasks = !no_reduction;
        o.spin_bitstate = spin_bitstate;
        if (!work_dir.empty()) {
            // an output like the others: one that cannot be made is a usage error
            // (exit 2) before any search, not SPIN "not run" and an unknown verdict
            std::error_code ec;
            std::filesystem::create_directories(work_dir, ec);
            if (ec || !std::filesystem::is_directory(work_dir)) {
                err << "hrcplan: --work-dir " << work_dir << ": cannot make it a directory: "
                    << (ec ? ec.message() : std::string("it is not a directory")) << "\n";
                return usage;
            }
        }
        o.spin_work_dir = work_dir;
        o.threads = threads;
        o.strict = strict;
        o.group = group;
        Progress progress(err, !no_progress, o.scenarios.size());
        if (!no_progress)
            o.progress = [&](const verify::VerifyProgress& p) {
                if (p.done)
                    progress.done(p.scenario);
                else
                    progress.update(p.scenario, describe(job, o.scenarios[p.scenario]), p.search);
            };
        const verify::VerifyReport report = verify::verify_job(job, o);
        progress.finish();
        const std::string words = verdict_words(report, o);
        const std::string name = display_name(file);
        if (!html.empty()) {
            if (auto why = write_output(
                    html, verify_html(job, report,
                                      {name, sha256_hex(loaded.text), flags(), strict, words}));
                !why.empty()) {
                err << "hrcplan: " << why << "\n";
                return usage;
            }
        }
        if (json) {
            out << report_json(job, report, name).dump(2) << "\n";
            return report.ok ? ok : failed;
        }
        report_text(out, job, report, o, words);
        err << render(report.findings, name, loaded.text);
        return report.ok ? ok : failed;
    }
};

} // namespace

std::unique_ptr<Command> add_verify(CLI::App& app) {
    auto cmd = std::make_unique<Verify>();
    cmd->app = app.add_subcommand(
        "verify", "Prove I1-I7 for every scenario and up to K failures (explorer and SPIN)");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    cmd->app
        ->add_option("--engine", cmd->engine,
                     "explore (the core's own explorer), spin, or both (default)")
        ->check(CLI::IsMember({"explore", "spin", "both"}));
    cmd->app
        ->add_option("--max-failures", cmd->max_failures,
                     "K: failures and losses of one run (default 2)")
        ->check(whole_in(0, 8));
    cmd->app->add_flag("--no-actor-loss", cmd->no_loss, "optional actors stay for the whole run");
    cmd->app->add_flag("--strict", cmd->strict,
                       "single points of failure and minimal failure sets are errors");
    cmd->app->add_flag("--json", cmd->json, "write the report as JSON");
    cmd->only.add_to(*cmd->app);
    cmd->app->add_flag(
        "--compact", cmd->compact,
        "hash compaction: the explorer stores 64-bit fingerprints instead of states and no "
        "trace (6-8 bytes a state; a violation is searched for again for its events; the "
        "probability that a state was missed is reported), SPIN's pan is built with -DHC4");
    cmd->app->add_flag(
        "--spin-bitstate", cmd->spin_bitstate,
        "SPIN: bitstate search (-DBITSTATE) for what exact search cannot hold; a clean result is "
        "reported incomplete (coverage is not exhaustive)");
    cmd->app->add_flag(
        "--no-reduction", cmd->no_reduction,
        "explorer: no reductions, neither symmetry between interchangeable actors nor dead tasks "
        "(then SPIN's state count is compared with the explorer's)");
    cmd->app
        ->add_option("-j,--threads", cmd->threads,
                     "explorer: worker threads (default: every core; scenarios in parallel, or one "
                     "scenario's "
                     "levels when there are fewer scenarios than cores)")
        ->check(whole_in(1, 256));
    cmd->app->add_flag(
        "--mpi", cmd->mpi,
#if HRCPLAN_HAVE_MPI
        "with --engine explore: spread each scenario's search over the processes that mpirun "
        "started (Open MPI: mpirun -np N hrcplan verify FILE --engine explore --mpi); rank 0 "
        "reports"
#else
        "not available: this hrcplan was built without Open MPI (tools/setup.sh installs it; "
        "rebuild)"
#endif
    );
    cmd->max_memory_option = cmd->app->add_option(
        "--max-memory", cmd->max_memory,
        "explorer: stop with an incomplete verdict past this resident memory, e.g. 2G or 512M "
        "(default: half of the machine's memory, within ulimit -v)");
    cmd->max_time_option =
        cmd->app->add_option("--max-time", cmd->max_time,
                             "stop every search (explorer, SPIN, failure sets) with an incomplete "
                             "verdict once this much time has passed, e.g. 90s, 10m or 2h "
                             "(default: no bound)");
    cmd->app->add_option(
        "--spin-budget", cmd->spin_budget,
        "SPIN beside the explorer stops here, the explorer deciding: Nx the explorer's time "
        "(at least 120 s), a duration such as 10m, or none (default 50x)");
    cmd->app->add_flag(
        "--no-progress", cmd->no_progress,
        "no progress line on stderr (printed about once a second during long searches)");
    cmd->app
        ->add_option("--work-dir", cmd->work_dir,
                     "keep SPIN's files here (model.pml, pan.c, trails)")
        ->check(non_empty_path());
    cmd->app
        ->add_option(
            "--html", cmd->html,
            "also write a self-contained HTML report to PATH: the graph, scenarios by engine and "
            "by property, counterexamples as timelines")
        ->check(non_empty_path());
    return cmd;
}

} // namespace hrcplan::cli
