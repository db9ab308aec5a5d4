// hrcplan run FILE: the core behind a line protocol. Monitor events come in as
// JSON lines on standard input (or through the MQTT bridge, mqtt.cpp);
// assignments, discards, recoveries and the end of the job go out as JSON lines,
// each flushed. An input that is malformed or does not fit the state gets an
// error line and changes nothing. With --journal every accepted event is appended
// and fsynced before anything is acted on; --resume rebuilds the exact state from
// the journal.
#include "cli/commands.hpp"
#include "cli/driver.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ostream>
#include <set>
#include <unistd.h>

namespace hrcplan::cli {

Result<Event> parse_event(const nlohmann::json& j) {
    if (!j.is_object())
        return InputError{"not a JSON object"};
    auto str = [&](const char* key) -> std::optional<std::string> {
        if (!j.contains(key) || !j[key].is_string())
            return std::nullopt;
        return j[key].get<std::string>();
    };
    if (j.contains("id") && !j["id"].is_string() && !j["id"].is_number_integer())
        return InputError{"\"id\" is a string or an integer"};
    auto event = str("event");
    if (!event)
        return InputError{"no \"event\""};
    if (*event == "succeeded" || *event == "failed") {
        auto task = str("task");
        if (!task)
            return InputError{"\"" + *event + "\" needs a \"task\""};
        if (*event == "succeeded")
            return Event{Succeeded{*task}};
        auto kind = str("kind").value_or("restorable");
        if (kind != "restorable" && kind != "non_restorable")
            return InputError{"\"kind\" is restorable or non_restorable, not " + kind};
        return Event{Failed{*task, kind == "restorable" ? FailureKind::restorable : FailureKind::non_restorable}};
    }
    if (*event == "actor_lost" || *event == "actor_joined") {
        auto actor = str("actor");
        if (!actor)
            return InputError{"\"" + *event + "\" needs an \"actor\""};
        return *event == "actor_lost" ? Event{ActorLost{*actor}} : Event{ActorJoined{*actor}};
    }
    if (*event == "level_changed") {
        auto human = str("human");
        if (!human)
            human = str("actor");
        if (!human || !j.contains("level") || !j["level"].is_number_integer())
            return InputError{"\"level_changed\" needs a \"human\" and an integer \"level\""};
        return Event{LevelChanged{*human, j["level"].get<int>()}};
    }
    return InputError{"unknown event \"" + *event + "\""};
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

// An event's "id", when it has one: a string, or an integer as its decimal text.
std::optional<std::string> event_id(const nlohmann::json& j) {
    if (!j.is_object() || !j.contains("id"))
        return std::nullopt;
    if (j["id"].is_string())
        return j["id"].get<std::string>();
    if (j["id"].is_number_integer())
        return std::to_string(j["id"].get<long long>());
    return std::nullopt;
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

std::optional<Scenario> scenario_from(const Job& job, const nlohmann::json& j) {
    if (!j.is_object() || !j.contains("present") || !j["present"].is_array() || !j.contains("levels"))
        return std::nullopt;
    Scenario s = full_scenario(job);
    std::fill(s.present.begin(), s.present.end(), false);
    for (const auto& n : j["present"]) {
        auto a = n.is_string() ? job.find_actor(n.get<std::string>()) : std::nullopt;
        if (!a)
            return std::nullopt;
        s.present[*a] = true;
    }
    for (const auto& [n, v] : j["levels"].items()) {
        auto a = job.find_actor(n);
        if (!a || !v.is_number_integer())
            return std::nullopt;
        s.level[*a] = v.get<int>();
    }
    return s;
}


} // namespace

Driver::~Driver() {
    if (journal_fd_ >= 0)
        ::close(journal_fd_);
}

bool Driver::finished() const { return cur_ && hrcplan::finished(cur_->state); }

// what changed between two states, as output lines
Changes changes(const State& before, const std::vector<NodeId>& observed, const State& after, bool first) {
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
        maybe.insert(maybe.end(), after.discard_candidates().begin(), after.discard_candidates().end());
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

void Driver::report(const State& before, const State* observed, const Scheduled& after, bool first) {
    const State& s = after.state;
    static const std::vector<NodeId> none;
    Changes c = changes(before, observed ? observed->discard_candidates() : none, s, first);
    // a running task of no more use: the cell stops it, its actor is free
    auto abandoned = [&](const Abandonment& a) {
        emit({{"event", "abandoned"},
              {"task", std::string(node_name(s, a.task))},
              {"actor", s.job().actor(a.actor).name},
              {"why", explain(s, a.task)}});
    };
    if (observed) {
        if (observed->bound_stopped_recovery())
            emit({{"event", "failure_bound"},
                  {"why", "the failure bound " + std::to_string(observed->options().max_failures) +
                              " is reached: no recovery path is inserted any more"}});
        for (const Abandonment& a : observed->abandoned())
            abandoned(a);
    }
    for (NodeId x : c.recovery)
        emit({{"event", "recovery"},
              {"task", std::string(node_name(s, x))},
              {"serves", std::string(node_name(s, s.graph().nodes[x].serves))}});
    auto was_abandoned = [&](NodeId x) {
        auto is = [x](const Abandonment& a) { return a.task == x; };
        return std::any_of(s.abandoned().begin(), s.abandoned().end(), is) ||
               (observed && std::any_of(observed->abandoned().begin(), observed->abandoned().end(), is));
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
        while (next_abandoned < s.abandoned().size() && s.abandoned()[next_abandoned].after_starts <= k + 1)
            abandoned(s.abandoned()[next_abandoned++]);
    }
    while (next_abandoned < s.abandoned().size())
        abandoned(s.abandoned()[next_abandoned++]);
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
    int max_failures = o.max_failures;
    Scenario sc;
    std::vector<std::pair<Event, std::optional<std::string>>> replay;
    bool fresh = false; ///< --resume of a journal with nothing in it
    if (o.resume) {
        if (o.journal_path.empty()) {
            err << "hrcplan: --resume needs --journal PATH\n";
            return usage;
        }
        // a last line without its newline was cut by a crash before its fsync
        // finished: it was never acknowledged, so it is dropped
        std::error_code ec;
        if (!std::filesystem::exists(o.journal_path, ec))
            std::ofstream(o.journal_path).flush(); // killed before it was made: nothing was accepted
        {
            std::string why;
            auto text = read_file(o.journal_path, why);
            if (!text) {
                err << "hrcplan: cannot read " << o.journal_path << ": " << why << "\n";
                return usage;
            }
            if (!text->empty() && text->back() != '\n') {
                auto keep = text->rfind('\n');
                std::filesystem::resize_file(o.journal_path, keep == std::string::npos ? 0 : keep + 1);
            }
        }
        std::ifstream in(o.journal_path);
        std::string line;
        std::size_t n = 0;
        bool header = false;
        while (std::getline(in, line)) {
            ++n;
            auto j = nlohmann::json::parse(line, nullptr, false);
            if (!header) {
                auto s = j.is_object() && j.contains("scenario") ? scenario_from(job, j["scenario"]) : std::nullopt;
                if (!s || j.value("job", std::string()) != std::string(job.name())) {
                    err << "hrcplan: " << o.journal_path << ":1: not a journal of job " << job.name() << "\n";
                    return failed;
                }
                sc = *s;
                if (j.contains("max_failures") && j["max_failures"].is_number_integer())
                    max_failures = j["max_failures"].get<int>();
                header = true;
                continue;
            }
            auto e = parse_event(j);
            if (!e.ok()) {
                err << "hrcplan: " << o.journal_path << ":" << n << ": " << e.error().message << "\n";
                return failed;
            }
            replay.emplace_back(e.value(), event_id(j));
        }
        if (!header)
            fresh = true; // killed before its header was on disk: nothing was accepted
        // a resumed run goes on in the journal's scenario; asking for another is an error
        if (header && (!o.scenario.levels.empty() || !o.scenario.without.empty())) {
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
    if (!o.journal_path.empty()) {
        if (!o.resume && std::ifstream(o.journal_path).good() && std::ifstream(o.journal_path).peek() != EOF) {
            err << "hrcplan: " << o.journal_path << " exists; --resume to go on from it\n";
            return usage;
        }
        journal_fd_ = ::open(o.journal_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (journal_fd_ < 0) {
            err << "hrcplan: cannot open " << o.journal_path << ": " << std::strerror(errno) << "\n";
            return usage;
        }
        if ((!o.resume || fresh) && !write_all(journal_fd_, nlohmann::json{{"job", std::string(job.name())},
                                                                           {"scenario", scenario_json(job, sc)},
                                                                           {"max_failures", max_failures}}
                                                                .dump())) {
            err << "hrcplan: cannot write " << o.journal_path << "\n";
            return failed;
        }
    }
    // the state before the first line of input
    cur_ = schedule(started.value());
    if (o.resume && !fresh) {
        for (const auto& [e, id] : replay) {
            auto next = observe(cur_->state, e);
            if (!next.ok()) {
                err << "hrcplan: the journal does not replay: " << describe(e) << ": " << next.error().message
                    << "\n";
                return failed;
            }
            cur_ = schedule(next.value());
            if (id)
                ids_.insert(*id);
            ++accepted_;
        }
        emit({{"event", "resumed"}, {"events", replay.size()}});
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

bool Driver::feed(std::string_view text, std::size_t number) {
    if (text.find_first_not_of(" \t\r") == std::string::npos)
        return true;
    auto j = nlohmann::json::parse(text, nullptr, false);
    auto e = j.is_discarded() ? Result<Event>(InputError{"not JSON"}) : parse_event(j);
    if (!e.ok()) {
        emit({{"event", "error"}, {"line", number}, {"message", e.error().message}});
        return true;
    }
    auto id = event_id(j);
    if (id && ids_.count(*id)) {
        // delivered again (MQTT's QoS 1 is at least once): acknowledged, not applied
        emit({{"event", "duplicate"}, {"line", number}, {"id", j["id"]}});
        return true;
    }
    auto next = observe(cur_->state, e.value());
    if (!next.ok()) {
        nlohmann::json line{{"event", "error"}, {"line", number}, {"message", next.error().message}};
        if (id)
            line["id"] = j["id"];
        emit(line);
        return true;
    }
    // accepted: on disk before it is acted on
    if (journal_fd_ >= 0) {
        auto entry = to_json(e.value());
        if (id)
            entry["id"] = j["id"];
        if (!write_all(journal_fd_, entry.dump())) {
            emit({{"event", "error"}, {"line", number}, {"message", "cannot write the journal; stopping"}});
            return false;
        }
    }
    if (id) {
        ids_.insert(*id);
        emit({{"event", "accepted"}, {"line", number}, {"id", j["id"]}});
    }
    ++accepted_;
    Scheduled after = schedule(next.value());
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
        std::string in;
        std::size_t line_no = 0, at = 0;
        char buf[1 << 16];
        for (;;) {
            ssize_t n = ::read(0, buf, sizeof buf);
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                break;
            in.append(buf, static_cast<std::size_t>(n));
            for (auto nl = in.find('\n', at); nl != std::string::npos; nl = in.find('\n', at)) {
                std::string_view line(in.data() + at, nl - at);
                at = nl + 1;
                if (!driver.feed(line, ++line_no)) {
                    flush();
                    return failed;
                }
            }
            in.erase(0, at);
            at = 0;
            flush();
        }
        if (!in.empty() && !driver.feed(in, ++line_no)) { // a last line without its newline
            flush();
            return failed;
        }
        flush();
        return ok;
    }
};

} // namespace

std::unique_ptr<Command> add_run(CLI::App& app) {
    auto cmd = std::make_unique<Run>();
    cmd->app = app.add_subcommand("run", "Run a job in a cell: monitor events in, assignments out (JSON lines)");
    cmd->app->add_option("file", cmd->options.file, "job file")->required();
    cmd->options.scenario.add_to(*cmd->app);
    cmd->app->add_option("--journal", cmd->options.journal_path, "append every accepted event to PATH (fsynced)");
    cmd->app->add_flag("--resume", cmd->options.resume, "rebuild the state from the journal, then go on");
    cmd->app->add_option("--max-failures", cmd->options.max_failures, "the run's failure bound (default 16)");
    cmd->app->add_option("--mqtt", cmd->mqtt_address,
                         "serve through an MQTT broker at HOST:PORT instead of standard input and output");
    cmd->app->add_option("--topic-prefix", cmd->mqtt.prefix, "MQTT topics under P (default hrcplan/JOB)");
    cmd->app->add_option("--client-id", cmd->mqtt.client_id, "MQTT client id (default hrcplan-JOB)");
    cmd->app->add_option("--connect-timeout", cmd->mqtt.connect_timeout,
                         "seconds to wait for the broker at start (default 30)");
    cmd->app->add_flag("--stay", cmd->mqtt.stay, "keep serving after the job is finished (MQTT)");
    return cmd;
}

} // namespace hrcplan::cli
