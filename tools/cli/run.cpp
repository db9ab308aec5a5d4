// hrcplan run FILE: hrcplan::runtime's Cell behind a line protocol. Monitor
// events come in as JSON lines on standard input (or through the MQTT bridge,
// mqtt.cpp); assignments, discards, recoveries and the end of the job go out as
// JSON lines, each flushed. This file is the shell: it reads lines, decodes them
// with the runtime's codec (hrcplan/runtime/json.hpp), applies them to the Cell
// and prints what it returns. The Cell does the rest: an input that does not fit
// the state changes nothing; with --journal every accepted event is appended
// (checksummed) and fsynced before anything is acted on, under an exclusive lock
// held for the life of the run; --resume rebuilds the exact state from the
// journal after checking every line, the format and the job's SHA-256.
#include "cli/commands.hpp"
#include "cli/driver.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/json.hpp>
#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <climits>
#include <iostream>
#include <ostream>
#include <sys/stat.h>
#include <unistd.h>

namespace hrcplan::cli {

namespace {

// the exit code of an error of the library's
int exit_of(const runtime::Error& e) {
    return e.kind == runtime::ErrorKind::journal_damaged ? failed : usage;
}

} // namespace

bool Driver::finished() const {
    return cell_ && cell_->finished();
}

int Driver::open(const DriverOptions& o, std::ostream& err) {
    err_ = &err;
    // `--journal j 2>> j`: any message on standard error would go into the journal
    // (the refusal itself damaged it); refused, said on standard output instead
    if (!o.journal_path.empty()) {
        struct stat journal {
        }, standard_error{};
        if (::stat(o.journal_path.c_str(), &journal) == 0 && ::fstat(2, &standard_error) == 0 &&
            S_ISREG(journal.st_mode) && journal.st_dev == standard_error.st_dev &&
            journal.st_ino == standard_error.st_ino) {
            emit({{"event", "error"},
                  {"why", o.journal_path +
                              " is the file of standard error: a journal must be a file of its "
                              "own (this message is not written there, which would damage it)"}});
            return usage;
        }
    }
    LoadedJob loaded = load_job(o.file, err);
    if (!loaded.job)
        return loaded.exit;
    const Job& job = *loaded.job;
    const std::string sha = runtime::sha256_hex(loaded.text);
    if (o.resume && o.journal_path.empty()) {
        err << "hrcplan: --resume needs --journal PATH\n";
        return usage;
    }
    std::optional<runtime::Journal> journal;
    if (!o.journal_path.empty()) {
        auto opened = runtime::Journal::open(o.journal_path, job, sha, o.resume);
        if (!opened.ok()) {
            if (opened.error().kind == runtime::ErrorKind::journal_exists)
                err << "hrcplan: " << o.journal_path << " exists; --resume to go on from it\n";
            else
                err << "hrcplan: " << opened.error().message << "\n";
            return exit_of(opened.error());
        }
        journal.emplace(std::move(opened).value());
        if (journal->torn_line())
            err << "hrcplan: " << o.journal_path << ":" << journal->torn_line()
                << ": dropped the last line, cut by a crash before it was acknowledged\n";
    }
    // a resumed run goes on in the journal's scenario; asking for another is an error
    const bool resumed = journal && o.resume && !journal->fresh();
    std::optional<Scenario> scenario;
    if (resumed && (!o.scenario.levels.empty() || !o.scenario.without.empty())) {
        const Scenario& sc = journal->contents().scenario;
        auto asked = o.scenario.scenario(job);
        if (!asked.ok() || !(asked.value() == sc)) {
            err << "hrcplan: --resume goes on in the journal's scenario (" << describe(job, sc)
                << "); --level/--without ask for "
                << (asked.ok() ? describe(job, asked.value()) : asked.error().message)
                << ": leave them out, or start a new journal\n";
            return usage;
        }
    }
    if (resumed && o.max_failures_given && o.max_failures != journal->contents().max_failures) {
        err << "hrcplan: --resume goes on with the journal's failure bound (--max-failures "
            << journal->contents().max_failures << "); --max-failures " << o.max_failures
            << " asks for another: leave it out, or start a new journal\n";
        return usage;
    }
    if (!resumed) {
        auto s = o.scenario.scenario(job);
        if (!s.ok()) {
            err << "hrcplan: " << s.error().message << "\n";
            return usage;
        }
        scenario = s.value();
    }
    runtime::CellOptions co;
    co.scenario = scenario;
    co.max_failures = o.max_failures;
    auto cell = runtime::Cell::open(job, sha, co, std::move(journal));
    if (!cell.ok()) {
        err << "hrcplan: " << cell.error().message << "\n";
        return exit_of(cell.error());
    }
    cell_.emplace(std::move(cell).value());
    for (const auto& out : cell_->opening())
        emit(runtime::to_json(out));
    return ok;
}

void Driver::too_long(std::size_t number) {
    emit({{"event", "error"},
          {"line", number},
          {"message", "the line is longer than " + std::to_string(max_line_bytes) +
                          " bytes (1 MiB): ignored"}});
}

bool Driver::feed(std::string_view text, std::size_t number) {
    if (text.size() > max_line_bytes) {
        too_long(number);
        return true;
    }
    if (text.find_first_not_of(" \t\r") == std::string::npos)
        return true;
    std::string invalid;
    auto j = runtime::parse_json(text, &invalid);
    auto id = runtime::event_id(j);
    auto error = [&](const std::string& message) {
        nlohmann::json line{{"event", "error"}, {"line", number}, {"message", message}};
        if (id)
            line["id"] = runtime::to_json(*id);
        emit(line);
        return true;
    };
    auto e = j.is_discarded() ? Result<Event>(InputError{invalid}) : runtime::parse_event(j);
    if (!e.ok())
        return error(e.error().message);
    auto applied = cell_->apply(e.value(), id);
    if (!applied.ok()) {
        if (applied.error().kind != runtime::ErrorKind::journal_io)
            return error(applied.error().message);
        nlohmann::json line{{"event", "error"},
                            {"line", number},
                            {"message", applied.error().message + "; stopping"}};
        if (id)
            line["id"] = runtime::to_json(*id);
        emit(line);
        if (err_) {
            // standard error too: the monitor reads standard output, the operator this
            *err_ << "hrcplan: " << applied.error().message << " (the event of line " << number;
            if (id) {
                // quoted by its first 60 bytes, as every value in a message (a
                // megabyte id made a megabyte message); the error line has it whole,
                // for the monitor to match
                std::string said = id->text();
                if (said.size() > 60) {
                    std::size_t cut = 60;
                    while (cut > 0 && (static_cast<unsigned char>(said[cut]) & 0xC0) == 0x80)
                        --cut; // not inside a UTF-8 character
                    said = said.substr(0, cut) + "... (" + std::to_string(said.size()) + " bytes)";
                }
                *err_ << ", id " << said;
            }
            *err_ << "); stopping\n";
            err_->flush();
        }
        return false; // the journal cannot be written
    }
    for (const auto& out : applied.value())
        emit(runtime::to_json(out, number));
    return true;
}

namespace {

struct Run : Command {
    DriverOptions options;
    std::string mqtt_address;
    MqttOptions mqtt;

    int run(std::ostream& o, std::ostream& err) override {
        options.max_failures_given = app->count("--max-failures") > 0;
        if (options.file == "-" && mqtt_address.empty()) {
            err << "hrcplan: run: the job cannot come from standard input: the monitor's events do "
                   "(with --mqtt it can)\n";
            return usage;
        }
        if (!mqtt_address.empty()) {
            auto colon = mqtt_address.rfind(':');
            if (colon == std::string::npos || colon == 0) {
                err << "hrcplan: --mqtt takes HOST:PORT, not " << mqtt_address << "\n";
                return usage;
            }
            mqtt.host = mqtt_address.substr(0, colon);
            try {
                std::size_t used = 0;
                mqtt.port = std::stoi(mqtt_address.substr(colon + 1), &used);
                if (used != mqtt_address.size() - colon - 1 || mqtt.port <= 0 || mqtt.port > 65535)
                    throw std::out_of_range("port");
            } catch (const std::exception&) {
                err << "hrcplan: --mqtt takes HOST:PORT with a port in 1..65535, not "
                    << mqtt_address << "\n";
                return usage;
            }
            return run_mqtt(options, mqtt, o, err);
        }
        // Output is flushed whenever hrcplan is about to wait for input: a lone
        // event's lines go out at once, a burst's in one write (a line is never
        // held back while hrcplan waits).
        std::string pending;
        Driver driver([&pending](const nlohmann::json& j) {
            pending += j.dump();
            pending += '\n';
        });
        auto flush = [&] {
            if (!pending.empty()) {
                o << pending;
                pending.clear();
            }
            o.flush();
        };
        if (int rc = driver.open(options, err); rc != ok) {
            flush();
            return rc;
        }
        flush();
        // `at`: where the current line starts; `scanned`: how far it has been
        // searched for its newline, so that a long line is not searched again on
        // every read. A line longer than the limit is dropped as it comes.
        std::string in;
        std::size_t line_no = 0, at = 0, scanned = 0;
        bool skipping = false; ///< inside a line already reported as too long
        char buf[1 << 16];
        for (;;) {
            ssize_t n = ::read(0, buf, sizeof buf);
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                break;
            in.append(buf, static_cast<std::size_t>(n));
            for (auto nl = in.find('\n', scanned); nl != std::string::npos;
                 nl = in.find('\n', scanned)) {
                std::string_view line(in.data() + at, nl - at);
                at = scanned = nl + 1;
                if (skipping) {
                    skipping = false;
                    continue;
                }
                if (!driver.feed(line, ++line_no)) {
                    flush();
                    return usage; // the journal cannot be written
                }
            }
            scanned = in.size();
            if (!skipping && scanned - at > max_line_bytes) {
                driver.too_long(++line_no);
                skipping = true;
            }
            if (skipping)
                at = scanned; // what is in the buffer of the long line is not kept
            in.erase(0, at);
            scanned -= at;
            at = 0;
            flush();
            if (!o) { // a reader that went away (EPIPE) or a full disk: stop, said
                err << "hrcplan: run: cannot write standard output: the run stops; "
                       "every event accepted is in the journal, if there is one (--resume "
                       "goes on)\n";
                return usage;
            }
        }
        if (!in.empty() && !skipping &&
            !driver.feed(in, ++line_no)) { // a last line without its newline
            flush();
            return usage;
        }
        flush();
        // the input ended: a run that ended blocked is exit 1, as for simulate
        // (docs/cli.md); finished, or stopped part way (--resume goes on), is 0
        if (!driver.finished() && blocked(driver.state()))
            return failed;
        return ok;
    }
};

} // namespace

std::unique_ptr<Command> add_run(CLI::App& app) {
    auto cmd = std::make_unique<Run>();
    cmd->app = app.add_subcommand(
        "run", "Run a job in a cell: monitor events in, assignments out (JSON lines)");
    cmd->app->add_option("file", cmd->options.file, "job file (- reads standard input with --mqtt)")
        ->required();
    cmd->options.scenario.add_to(*cmd->app);
    cmd->app
        ->add_option("--journal", cmd->options.journal_path,
                     "append every accepted event to PATH (fsynced)")
        ->check(non_empty_path());
    cmd->app->add_flag("--resume", cmd->options.resume,
                       "rebuild the state from the journal, then go on");
    cmd->app
        ->add_option("--max-failures", cmd->options.max_failures,
                     "the run's failure bound (default 16)")
        ->check(whole_in(0, INT_MAX));
    cmd->app->add_option(
        "--mqtt", cmd->mqtt_address,
        "serve through an MQTT broker at HOST:PORT instead of standard input and output");
    cmd->app->add_option("--topic-prefix", cmd->mqtt.prefix,
                         "MQTT topics under P (default hrcplan/JOB)");
    cmd->app
        ->add_option("--client-id", cmd->mqtt.client_id,
                     "MQTT client id (default hrcplan:PREFIX, the topic prefix's)")
        ->each([m = &cmd->mqtt](const std::string&) { m->client_id_given = true; });
    cmd->app
        ->add_option("--connect-timeout", cmd->mqtt.connect_timeout,
                     "seconds to wait for the broker at start (default 30)")
        ->check(finite_in(0, 86400));
    cmd->app->add_flag("--stay", cmd->mqtt.stay, "keep serving after the job is finished (MQTT)");
    cmd->app->add_flag("--take-over", cmd->mqtt.take_over,
                       "start even if another bridge's status on the broker says online (MQTT)");
    return cmd;
}

} // namespace hrcplan::cli
