// hrcplan run FILE: the core behind a line protocol. Monitor events come in as
// JSON lines on standard input; assignments, discards, recoveries and the end of
// the job go out as JSON lines, each flushed. An input that is malformed or does
// not fit the state gets an error line and changes nothing. With --journal every
// accepted event is appended and fsynced before anything is acted on; --resume
// rebuilds the exact state from the journal.
#include "cli/commands.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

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

namespace {

// A monitor event from one JSON object, or why not.
Result<Event> parse_event(const nlohmann::json& j) {
    if (!j.is_object())
        return InputError{"not a JSON object"};
    auto str = [&](const char* key) -> std::optional<std::string> {
        if (!j.contains(key) || !j[key].is_string())
            return std::nullopt;
        return j[key].get<std::string>();
    };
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

// An append-only journal: one header line, then one accepted event per line,
// each written with write(2) and fsync(2) before the event is acted on.
class Journal {
public:
    bool open(const std::string& path, std::string& why) {
        fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (fd_ < 0)
            why = std::strerror(errno);
        return fd_ >= 0;
    }
    bool append(const std::string& line) {
        std::string l = line + "\n";
        const char* p = l.data();
        std::size_t left = l.size();
        while (left) {
            ssize_t n = ::write(fd_, p, left);
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                return false;
            p += n;
            left -= static_cast<std::size_t>(n);
        }
        return ::fsync(fd_) == 0;
    }
    bool is_open() const { return fd_ >= 0; }
    ~Journal() {
        if (fd_ >= 0)
            ::close(fd_);
    }

private:
    int fd_ = -1;
};

struct Run : Command {
    std::string file, journal_path;
    ScenarioOptions scenario;
    bool resume = false;
    int max_failures = 16;

    std::ostream* out = nullptr;
    void emit(const nlohmann::json& j) { *out << j.dump() << "\n" << std::flush; }

    // what changed between two states, as output lines
    void report(const State& before, const Scheduled& after, bool first) {
        const State& s = after.state;
        for (NodeId x = static_cast<NodeId>(first ? 0 : before.node_count()); x < s.node_count(); ++x)
            if (x >= s.job().top_level_count())
                emit({{"event", "recovery"},
                      {"task", std::string(node_name(s, x))},
                      {"serves", std::string(node_name(s, s.graph().nodes[x].serves))}});
        for (NodeId x = 0; x < s.node_count(); ++x) {
            bool was = !first && x < before.node_count() && discarded(before, x);
            if (discarded(s, x) && !was)
                emit({{"event", "discarded"}, {"task", std::string(node_name(s, x))}, {"why", explain(s, x)}});
        }
        for (const auto& a : after.assignments)
            emit({{"event", "start"},
                  {"task", std::string(node_name(s, a.task))},
                  {"actor", s.job().actor(a.actor).name},
                  {"description", std::string(s.job().description(origin(s, a.task)))}});
        if (finished(s))
            emit({{"event", "finished"}, {"task", std::string(s.job().id(s.job().final_task()))}});
        else if (auto why = blocked(s))
            emit({{"event", "blocked"}, {"why", *why}});
    }

    int run(std::ostream& o, std::ostream& err) override {
        out = &o;
        LoadedJob loaded = load_job(file, err);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        Scenario sc;
        std::vector<Event> replay;
        bool fresh = false; ///< --resume of a journal with nothing in it
        if (resume) {
            if (journal_path.empty()) {
                err << "hrcplan: --resume needs --journal PATH\n";
                return usage;
            }
            // a last line without its newline was cut by a crash before its fsync
            // finished: it was never acknowledged, so it is dropped
            std::error_code ec;
            if (!std::filesystem::exists(journal_path, ec))
                std::ofstream(journal_path).flush(); // killed before it was made: nothing was accepted
            {
                std::string why;
                auto text = read_file(journal_path, why);
                if (!text) {
                    err << "hrcplan: cannot read " << journal_path << ": " << why << "\n";
                    return usage;
                }
                if (!text->empty() && text->back() != '\n') {
                    auto keep = text->rfind('\n');
                    std::filesystem::resize_file(journal_path, keep == std::string::npos ? 0 : keep + 1);
                }
            }
            std::ifstream in(journal_path);
            std::string line;
            std::size_t n = 0;
            bool header = false;
            while (std::getline(in, line)) {
                ++n;
                auto j = nlohmann::json::parse(line, nullptr, false);
                if (!header) {
                    auto s = j.is_object() && j.contains("scenario") ? scenario_from(job, j["scenario"]) : std::nullopt;
                    if (!s || j.value("job", std::string()) != std::string(job.name())) {
                        err << "hrcplan: " << journal_path << ":1: not a journal of job " << job.name() << "\n";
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
                    err << "hrcplan: " << journal_path << ":" << n << ": " << e.error().message << "\n";
                    return failed;
                }
                replay.push_back(e.value());
            }
            if (!header)
                fresh = true; // killed before its header was on disk: nothing was accepted
        }
        if (!resume || fresh) {
            auto s = scenario.scenario(job);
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
        Journal journal;
        if (!journal_path.empty()) {
            std::string why;
            if (!resume && std::ifstream(journal_path).good() && std::ifstream(journal_path).peek() != EOF) {
                err << "hrcplan: " << journal_path << " exists; --resume to go on from it\n";
                return usage;
            }
            if (!journal.open(journal_path, why)) {
                err << "hrcplan: cannot open " << journal_path << ": " << why << "\n";
                return usage;
            }
            if ((!resume || fresh) && !journal.append(nlohmann::json{{"job", std::string(job.name())},
                                                          {"scenario", scenario_json(job, sc)},
                                                          {"max_failures", max_failures}}
                                               .dump())) {
                err << "hrcplan: cannot write " << journal_path << "\n";
                return failed;
            }
        }
        // the state before the first line of input
        Scheduled cur = schedule(started.value());
        if (resume && !fresh) {
            for (const Event& e : replay) {
                auto next = observe(cur.state, e);
                if (!next.ok()) {
                    err << "hrcplan: the journal does not replay: " << describe(e) << ": " << next.error().message
                        << "\n";
                    return failed;
                }
                cur = schedule(next.value());
            }
            emit({{"event", "resumed"}, {"events", replay.size()}});
            for (NodeId x = 0; x < cur.state.node_count(); ++x)
                if (cur.state.status(x) == Status::running)
                    emit({{"event", "running"},
                          {"task", std::string(node_name(cur.state, x))},
                          {"actor", job.actor(cur.state.run(x).actor).name}});
            if (finished(cur.state))
                emit({{"event", "finished"}, {"task", std::string(job.id(job.final_task()))}});
        } else {
            if (fresh)
                emit({{"event", "resumed"}, {"events", 0}});
            emit({{"event", "scenario"}, {"scenario", scenario_json(job, sc)}, {"description", describe(job, sc)}});
            report(started.value(), cur, true);
        }
        std::string line;
        std::size_t line_no = 0;
        while (std::getline(std::cin, line)) {
            ++line_no;
            if (line.find_first_not_of(" \t\r") == std::string::npos)
                continue;
            auto j = nlohmann::json::parse(line, nullptr, false);
            auto e = j.is_discarded() ? Result<Event>(InputError{"not JSON"}) : parse_event(j);
            if (!e.ok()) {
                emit({{"event", "error"}, {"line", line_no}, {"message", e.error().message}});
                continue;
            }
            auto next = observe(cur.state, e.value());
            if (!next.ok()) {
                emit({{"event", "error"}, {"line", line_no}, {"message", next.error().message}});
                continue;
            }
            // accepted: on disk before it is acted on
            if (journal.is_open() && !journal.append(to_json(e.value()).dump())) {
                emit({{"event", "error"}, {"line", line_no}, {"message", "cannot write the journal; stopping"}});
                return failed;
            }
            Scheduled after = schedule(next.value());
            report(cur.state, after, false);
            cur = std::move(after);
        }
        return ok;
    }
};

} // namespace

std::unique_ptr<Command> add_run(CLI::App& app) {
    auto cmd = std::make_unique<Run>();
    cmd->app = app.add_subcommand("run", "Run a job in a cell: monitor events in, assignments out (JSON lines)");
    cmd->app->add_option("file", cmd->file, "job file")->required();
    cmd->scenario.add_to(*cmd->app);
    cmd->app->add_option("--journal", cmd->journal_path, "append every accepted event to PATH (fsynced)");
    cmd->app->add_flag("--resume", cmd->resume, "rebuild the state from the journal, then go on");
    cmd->app->add_option("--max-failures", cmd->max_failures, "the run's failure bound (default 16)");
    return cmd;
}

} // namespace hrcplan::cli
