// hrcplan run FILE: the core behind a line protocol. Monitor events come in as
// JSON lines on standard input (or through the MQTT bridge, mqtt.cpp);
// assignments, discards, recoveries and the end of the job go out as JSON lines,
// each flushed. An input that is malformed or does not fit the state gets an
// error line and changes nothing. With --journal every accepted event is appended
// (checksummed, journal.hpp) and fsynced before anything is acted on, under an
// exclusive lock held for the life of the run; --resume rebuilds the exact state
// from the journal after checking every line, the format and the job's SHA-256.
#include "cli/commands.hpp"
#include "cli/digest.hpp"
#include "cli/driver.hpp"
#include "cli/journal.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ostream>
#include <set>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace hrcplan::cli {

namespace {
// A value as the error names it: its JSON text, cut after 60 bytes (an error
// line never repeats a megabyte of input).
std::string shown(const nlohmann::json& v) {
    std::string text = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    if (text.size() > 60) {
        std::size_t cut = 60;
        while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0u) == 0x80u)
            --cut; // not inside a UTF-8 sequence: the error line is dumped as JSON
        text = text.substr(0, cut) + "...";
    }
    return text;
}
} // namespace

Result<Event> parse_event(const nlohmann::json& j) {
    if (!j.is_object())
        return InputError{"not a JSON object"};
    if (j.contains("id") && !j["id"].is_string() && !j["id"].is_number_integer())
        return InputError{"\"id\" is a string or an integer"};
    if (!j.contains("event"))
        return InputError{"no \"event\""};
    if (!j["event"].is_string())
        return InputError{"\"event\" must be a string, not " + shown(j["event"])};
    const std::string event = j["event"].get<std::string>();
    // every field an event may have; anything else is refused, so that a typo
    // ("kine") is an error rather than a default
    const std::vector<std::string_view>* fields = nullptr;
    static const std::vector<std::string_view> task_fields{"event", "id", "task"};
    static const std::vector<std::string_view> failed_fields{"event", "id", "task", "kind"};
    static const std::vector<std::string_view> actor_fields{"event", "id", "actor"};
    static const std::vector<std::string_view> level_fields{"event", "id", "human", "level"};
    if (event == "succeeded")
        fields = &task_fields;
    else if (event == "failed")
        fields = &failed_fields;
    else if (event == "actor_lost" || event == "actor_joined")
        fields = &actor_fields;
    else if (event == "level_changed")
        fields = &level_fields;
    else
        return InputError{"unknown event " + shown(j["event"])};
    for (const auto& [key, value] : j.items())
        if (std::find(fields->begin(), fields->end(), key) == fields->end())
            return InputError{"unknown field " + shown(nlohmann::json(key)) + " in a \"" + event + "\" event"};
    auto str = [&](const char* key) -> Result<std::string> {
        if (!j.contains(key))
            return InputError{"\"" + event + "\" needs a \"" + key + "\""};
        if (!j[key].is_string())
            return InputError{"\"" + std::string(key) + "\" must be a string, not " + shown(j[key])};
        return j[key].get<std::string>();
    };
    if (event == "succeeded" || event == "failed") {
        auto task = str("task");
        if (!task.ok())
            return task.error();
        if (event == "succeeded")
            return Event{Succeeded{task.value()}};
        auto kind = str("kind");
        if (!kind.ok())
            return kind.error();
        if (kind.value() != "restorable" && kind.value() != "non_restorable")
            return InputError{"\"kind\" is \"restorable\" or \"non_restorable\", not " + shown(j["kind"])};
        return Event{Failed{task.value(),
                            kind.value() == "restorable" ? FailureKind::restorable : FailureKind::non_restorable}};
    }
    if (event == "actor_lost" || event == "actor_joined") {
        auto actor = str("actor");
        if (!actor.ok())
            return actor.error();
        return event == "actor_lost" ? Event{ActorLost{actor.value()}} : Event{ActorJoined{actor.value()}};
    }
    auto human = str("human");
    if (!human.ok())
        return human.error();
    if (!j.contains("level"))
        return InputError{"\"level_changed\" needs a \"level\""};
    const auto& level = j["level"];
    if (!level.is_number_integer())
        return InputError{"\"level\" must be an integer, not " + shown(level)};
    // no narrowing: 4294967297 is not level 1 (the human's range is the core's check)
    if (level.is_number_unsigned() ? level.get<std::uint64_t>() > static_cast<std::uint64_t>(INT_MAX)
                                   : level.get<std::int64_t>() > INT_MAX || level.get<std::int64_t>() < INT_MIN)
        return InputError{"\"level\" " + shown(level) + " is out of range"};
    return Event{LevelChanged{human.value(), static_cast<int>(level.get<std::int64_t>())}};
}

nlohmann::json to_json(const Event& e) {
    struct V {
        nlohmann::json operator()(const Succeeded& x) const { return {{"event", "succeeded"}, {"task", x.task}}; }
        nlohmann::json operator()(const Failed& x) const {
            return {{"event", "failed"}, {"task", x.task}, {"kind", std::string(to_string(x.kind))}};
        }
        nlohmann::json operator()(const ActorLost& x) const { return {{"event", "actor_lost"}, {"actor", x.actor}}; }
        nlohmann::json operator()(const ActorJoined& x) const {
            return {{"event", "actor_joined"}, {"actor", x.actor}};
        }
        nlohmann::json operator()(const LevelChanged& x) const {
            return {{"event", "level_changed"}, {"human", x.human}, {"level", x.level}};
        }
    };
    return std::visit(V{}, e);
}

namespace {

// An event's "id" as a key: its JSON text, so that ids compare as JSON values,
// type and all ("1" is not 1, 18446744073709551615 is not -1).
std::optional<std::string> event_id(const nlohmann::json& j) {
    if (!j.is_object() || !j.contains("id") || !(j["id"].is_string() || j["id"].is_number_integer()))
        return std::nullopt;
    return j["id"].dump();
}

bool write_all(int fd, const std::string& line) {
    std::string l = line + "\n";
    const char* p = l.data();
    std::size_t left = l.size();
    while (left) {
        ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            return false;
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    return ::fsync(fd) == 0;
}

nlohmann::json scenario_json(const Job& job, const Scenario& s) {
    nlohmann::json present = nlohmann::json::array(), levels = nlohmann::json::object();
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (s.present[a])
            present.push_back(job.actor(a).name);
        levels[job.actor(a).name] = s.level[a];
    }
    return {{"present", present}, {"levels", levels}};
}


} // namespace

Driver::~Driver() {
    if (journal_fd_ >= 0)
        ::close(journal_fd_);
}

bool Driver::finished() const { return cur_ && hrcplan::finished(cur_->state); }

// what changed between two states, as output lines
Changes changes(const State& before, const std::vector<NodeId>& observed, const Scheduled& scheduled,
                bool first) {
    const State& after = scheduled.state;
    Changes c;
    for (NodeId x = static_cast<NodeId>(first ? 0 : before.node_count()); x < after.node_count(); ++x)
        if (x >= after.job().top_level_count())
            c.recovery.push_back(x);
    // what the two transitions may have discarded (the core's candidates), in
    // node order: O(what changed), not O(n), per event
    std::vector<NodeId> maybe;
    if (first) {
        for (NodeId x = 0; x < after.node_count(); ++x)
            maybe.push_back(x);
    } else {
        maybe = observed;
        const auto& more = scheduled.effects.discard_candidates;
        maybe.insert(maybe.end(), more.begin(), more.end());
        std::sort(maybe.begin(), maybe.end());
        maybe.erase(std::unique(maybe.begin(), maybe.end()), maybe.end());
    }
    for (NodeId x : maybe) {
        bool was = !first && x < before.node_count() && discarded(before, x);
        if (x < after.node_count() && discarded(after, x) && !was)
            c.discarded.push_back(x);
    }
    return c;
}

void Driver::report(const State& before, const Observed* observed, const Scheduled& after, bool first) {
    const State& s = after.state;
    static const std::vector<NodeId> none;
    Changes c = changes(before, observed ? observed->effects.discard_candidates : none, after, first);
    const std::vector<Abandonment>& starts_abandoned = after.effects.abandoned;
    // a running task of no more use: the cell stops it, its actor is free
    auto abandoned = [&](const Abandonment& a) {
        emit({{"event", "abandoned"},
              {"task", std::string(node_name(s, a.task))},
              {"actor", s.job().actor(a.actor).name},
              {"why", explain(s, a.task)}});
    };
    if (observed) {
        if (observed->effects.bound_stopped_recovery)
            emit({{"event", "failure_bound"},
                  {"why", "the failure bound " + std::to_string(observed->state.options().max_failures) +
                              " is reached: no recovery path is inserted any more"}});
        for (const Abandonment& a : observed->effects.abandoned)
            abandoned(a);
    }
    for (NodeId x : c.recovery)
        emit({{"event", "recovery"},
              {"task", std::string(node_name(s, x))},
              {"serves", std::string(node_name(s, detail::graph_of(s).nodes[x].serves))}});
    auto was_abandoned = [&](NodeId x) {
        auto is = [x](const Abandonment& a) { return a.task == x; };
        return std::any_of(starts_abandoned.begin(), starts_abandoned.end(), is) ||
               (observed && std::any_of(observed->effects.abandoned.begin(), observed->effects.abandoned.end(), is));
    };
    for (NodeId x : c.discarded)
        if (!was_abandoned(x)) // said by its `abandoned` line
            emit({{"event", "discarded"}, {"task", std::string(node_name(s, x))}, {"why", explain(s, x)}});
    std::size_t next_abandoned = 0;
    for (std::size_t k = 0; k < after.assignments.size(); ++k) {
        const auto& a = after.assignments[k];
        emit({{"event", "start"},
              {"task", std::string(node_name(s, a.task))},
              {"actor", s.job().actor(a.actor).name},
              {"description", std::string(s.job().description(origin(s, a.task)))}});
        while (next_abandoned < starts_abandoned.size() && starts_abandoned[next_abandoned].after_starts <= k + 1)
            abandoned(starts_abandoned[next_abandoned++]);
    }
    while (next_abandoned < starts_abandoned.size())
        abandoned(starts_abandoned[next_abandoned++]);
    if (hrcplan::finished(s))
        emit({{"event", "finished"}, {"task", std::string(s.job().id(s.job().final_task()))}});
    else if (auto why = blocked(s))
        emit({{"event", "blocked"}, {"why", *why}});
}

int Driver::open(const DriverOptions& o, std::ostream& err) {
    LoadedJob loaded = load_job(o.file, err);
    if (!loaded.job)
        return loaded.exit;
    job_ = *loaded.job;
    const Job& job = *job_;
    const std::string sha = sha256_hex(loaded.text);
    int max_failures = o.max_failures;
    Scenario sc;
    JournalRead read;
    read.fresh = true;
    if (o.resume && o.journal_path.empty()) {
        err << "hrcplan: --resume needs --journal PATH\n";
        return usage;
    }
    if (!o.journal_path.empty()) {
        const std::string& path = o.journal_path;
        // one descriptor for the life of the run, locked: a second run on the
        // same journal stops at once instead of appending beside this one
        journal_fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (journal_fd_ < 0) {
            err << "hrcplan: cannot open " << path << ": " << std::strerror(errno) << "\n";
            return usage;
        }
        struct stat st {};
        if (::fstat(journal_fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
            err << "hrcplan: " << path << " is not a regular file: a journal must be one\n";
            return usage;
        }
        if (::flock(journal_fd_, LOCK_EX | LOCK_NB) != 0) {
            if (errno == EWOULDBLOCK)
                err << "hrcplan: " << path << " is in use by another hrcplan run (it is locked)\n";
            else
                err << "hrcplan: cannot lock " << path << ": " << std::strerror(errno) << "\n";
            return usage;
        }
        std::string bytes;
        for (;;) {
            char buf[1 << 16];
            ssize_t n = ::pread(journal_fd_, buf, sizeof buf, static_cast<off_t>(bytes.size()));
            if (n < 0 && errno == EINTR)
                continue;
            if (n < 0) {
                err << "hrcplan: cannot read " << path << ": " << std::strerror(errno) << "\n";
                return usage;
            }
            if (n == 0)
                break;
            bytes.append(buf, static_cast<std::size_t>(n));
        }
        if (!o.resume && !bytes.empty()) {
            err << "hrcplan: " << path << " exists; --resume to go on from it\n";
            return usage;
        }
        if (o.resume) {
            read = read_journal(job, sha, bytes);
            if (!read.error.empty()) {
                err << "hrcplan: " << path << ":" << read.error_line << ": " << read.error << "\n";
                return failed;
            }
            if (read.keep < bytes.size()) {
                // a last line without its newline was cut by a crash before its
                // fsync finished: it was never acknowledged, so it is dropped
                if (::ftruncate(journal_fd_, static_cast<off_t>(read.keep)) != 0 || ::fsync(journal_fd_) != 0) {
                    err << "hrcplan: cannot cut the torn last line of " << path << ": " << std::strerror(errno)
                        << "\n";
                    return usage;
                }
                err << "hrcplan: " << path << ":" << read.torn_line
                    << ": dropped the last line, cut by a crash before it was acknowledged\n";
            }
            if (!read.fresh) {
                sc = read.scenario;
                max_failures = read.max_failures;
                last_crc_ = read.last_crc;
            }
            // a resumed run goes on in the journal's scenario; asking for another is an error
            if (!read.fresh && (!o.scenario.levels.empty() || !o.scenario.without.empty())) {
                auto asked = o.scenario.scenario(job);
                if (!asked.ok() || !(asked.value() == sc)) {
                    err << "hrcplan: --resume goes on in the journal's scenario (" << describe(job, sc)
                        << "); --level/--without ask for "
                        << (asked.ok() ? describe(job, asked.value()) : asked.error().message)
                        << ": leave them out, or start a new journal\n";
                    return usage;
                }
            }
        }
    }
    const bool fresh = o.resume && read.fresh; ///< --resume of a journal with nothing in it
    if (!o.resume || fresh) {
        auto s = o.scenario.scenario(job);
        if (!s.ok()) {
            err << "hrcplan: " << s.error().message << "\n";
            return usage;
        }
        sc = s.value();
    }
    auto started = start(job, sc, StartOptions{max_failures});
    if (!started.ok()) {
        err << "hrcplan: " << started.error().message << "\n";
        return usage;
    }
    if (journal_fd_ >= 0 && (!o.resume || fresh)) {
        auto line = journal_line(journal_header(job, sha, sc, max_failures).dump(), 0, last_crc_);
        if (!write_all(journal_fd_, line)) {
            err << "hrcplan: cannot write " << o.journal_path << ": " << std::strerror(errno) << "\n";
            return usage;
        }
    }
    // the state before the first line of input
    cur_ = schedule(started.value());
    if (o.resume && !fresh) {
        for (const auto& entry : read.entries) {
            if (finished()) {
                err << "hrcplan: " << o.journal_path << ":" << entry.line
                    << ": an event after the job was finished: the journal is damaged\n";
                return failed;
            }
            auto next = observe(cur_->state, entry.event);
            if (!next.ok()) {
                err << "hrcplan: " << o.journal_path << ":" << entry.line
                    << ": the journal does not replay: " << describe(entry.event) << ": " << next.error().message
                    << "\n";
                return failed;
            }
            cur_ = schedule(next.value());
            if (entry.id)
                ids_[entry.id->dump()] = to_json(entry.event).dump();
            ++accepted_;
        }
        emit({{"event", "resumed"}, {"events", read.entries.size()}});
        for (NodeId x = 0; x < cur_->state.node_count(); ++x)
            if (cur_->state.status(x) == Status::running)
                emit({{"event", "running"},
                      {"task", std::string(node_name(cur_->state, x))},
                      {"actor", job.actor(cur_->state.run(x).actor).name}});
        if (finished())
            emit({{"event", "finished"}, {"task", std::string(job.id(job.final_task()))}});
    } else {
        if (fresh)
            emit({{"event", "resumed"}, {"events", 0}});
        emit({{"event", "scenario"}, {"scenario", scenario_json(job, sc)}, {"description", describe(job, sc)}});
        report(started.value(), nullptr, *cur_, true);
    }
    return ok;
}

void Driver::too_long(std::size_t number) {
    emit({{"event", "error"},
          {"line", number},
          {"message", "the line is longer than " + std::to_string(max_line_bytes) + " bytes (1 MiB): ignored"}});
}

bool Driver::feed(std::string_view text, std::size_t number) {
    if (text.size() > max_line_bytes) {
        too_long(number);
        return true;
    }
    if (text.find_first_not_of(" \t\r") == std::string::npos)
        return true;
    auto j = nlohmann::json::parse(text, nullptr, false);
    auto id = event_id(j);
    auto error = [&](const std::string& message) {
        nlohmann::json line{{"event", "error"}, {"line", number}, {"message", message}};
        if (id)
            line["id"] = j["id"];
        emit(line);
        return true;
    };
    auto e = j.is_discarded() ? Result<Event>(InputError{"not JSON"}) : parse_event(j);
    if (!e.ok())
        return error(e.error().message);
    const std::string payload = to_json(e.value()).dump();
    if (id) {
        if (auto seen = ids_.find(*id); seen != ids_.end()) {
            if (seen->second != payload)
                return error("the id " + *id + " was already used for another event (" + seen->second +
                             "): not applied");
            // delivered again (MQTT's QoS 1 is at least once): acknowledged, not applied
            emit({{"event", "duplicate"}, {"line", number}, {"id", j["id"]}});
            return true;
        }
    }
    if (finished())
        return error("the job is finished: no event applies any more");
    auto next = observe_effects(cur_->state, e.value());
    if (!next.ok())
        return error(next.error().message);
    // accepted: on disk before it is acted on
    if (journal_fd_ >= 0) {
        auto entry = to_json(e.value());
        if (id)
            entry["id"] = j["id"];
        std::uint32_t crc = 0;
        if (!write_all(journal_fd_, journal_line(entry.dump(), last_crc_, crc))) {
            emit({{"event", "error"},
                  {"line", number},
                  {"message", std::string("cannot write the journal (") + std::strerror(errno) + "); stopping"}});
            return false;
        }
        last_crc_ = crc;
    }
    if (id) {
        ids_[*id] = payload;
        emit({{"event", "accepted"}, {"line", number}, {"id", j["id"]}});
    }
    ++accepted_;
    Scheduled after = schedule(next.value().state);
    report(cur_->state, &next.value(), after, false);
    cur_ = std::move(after);
    return true;
}

namespace {

struct Run : Command {
    DriverOptions options;
    std::string mqtt_address;
    MqttOptions mqtt;

    int run(std::ostream& o, std::ostream& err) override {
        if (options.file == "-" && mqtt_address.empty()) {
            err << "hrcplan: run: the job cannot come from standard input: the monitor's events do (with --mqtt it can)\n";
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
                err << "hrcplan: --mqtt takes HOST:PORT with a port in 1..65535, not " << mqtt_address << "\n";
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
            for (auto nl = in.find('\n', scanned); nl != std::string::npos; nl = in.find('\n', scanned)) {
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
        }
        if (!in.empty() && !skipping && !driver.feed(in, ++line_no)) { // a last line without its newline
            flush();
            return usage;
        }
        flush();
        return ok;
    }
};

} // namespace

std::unique_ptr<Command> add_run(CLI::App& app) {
    auto cmd = std::make_unique<Run>();
    cmd->app = app.add_subcommand("run", "Run a job in a cell: monitor events in, assignments out (JSON lines)");
    cmd->app->add_option("file", cmd->options.file, "job file (- reads standard input with --mqtt)")->required();
    cmd->options.scenario.add_to(*cmd->app);
    cmd->app->add_option("--journal", cmd->options.journal_path, "append every accepted event to PATH (fsynced)");
    cmd->app->add_flag("--resume", cmd->options.resume, "rebuild the state from the journal, then go on");
    cmd->app->add_option("--max-failures", cmd->options.max_failures, "the run's failure bound (default 16)")
        ->check(CLI::Range(0, INT_MAX));
    cmd->app->add_option("--mqtt", cmd->mqtt_address,
                         "serve through an MQTT broker at HOST:PORT instead of standard input and output");
    cmd->app->add_option("--topic-prefix", cmd->mqtt.prefix, "MQTT topics under P (default hrcplan/JOB)");
    cmd->app->add_option("--client-id", cmd->mqtt.client_id, "MQTT client id (default hrcplan-JOB)");
    cmd->app
        ->add_option("--connect-timeout", cmd->mqtt.connect_timeout,
                     "seconds to wait for the broker at start (default 30)")
        ->check(finite_in(0, 86400));
    cmd->app->add_flag("--stay", cmd->mqtt.stay, "keep serving after the job is finished (MQTT)");
    return cmd;
}

} // namespace hrcplan::cli
