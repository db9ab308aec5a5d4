// The cell driver (hrcplan/runtime/cell.hpp): the core, the journal, duplicate
// ids and the outputs of every transition.
#include <hrcplan/runtime/cell.hpp>
#include <hrcplan/runtime/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ostream>

namespace hrcplan::runtime {

namespace {

bool valid_utf8(const std::string& s) {
    try {
        static_cast<void>(nlohmann::json(s).dump());
        return true;
    } catch (const nlohmann::json::exception&) {
        return false;
    }
}

// the id as the outputs show it: ` [id "e1"]`
std::string id_note(const EventId* id) {
    return id ? " [id " + id->text() + "]" : std::string();
}

} // namespace

std::string describe(const Output& output) {
    struct V {
        std::string operator()(const ScenarioChosen& x) const {
            return "scenario " + x.description;
        }
        std::string operator()(const Start& x) const {
            return "start " + x.task + " on " + x.actor + " (" + x.description + ")";
        }
        std::string operator()(const Discarded& x) const {
            return "discarded " + x.task + ": " + x.why;
        }
        std::string operator()(const Recovery& x) const {
            return "recovery " + x.task + " serves " + x.serves;
        }
        std::string operator()(const Abandoned& x) const {
            return "abandoned " + x.task + " on " + x.actor + ": " + x.why;
        }
        std::string operator()(const FailureBound& x) const { return "failure bound: " + x.why; }
        std::string operator()(const Finished& x) const { return "finished (" + x.task + ")"; }
        std::string operator()(const Blocked& x) const { return "blocked: " + x.why; }
        std::string operator()(const Accepted& x) const { return "accepted " + x.id.text(); }
        std::string operator()(const Duplicate& x) const {
            return "duplicate " + x.id.text() + ": not applied again";
        }
        std::string operator()(const Resumed& x) const {
            return "resumed from " + std::to_string(x.events) + " events";
        }
        std::string operator()(const Running& x) const {
            return "running " + x.task + " on " + x.actor;
        }
    };
    return std::visit(V{}, output);
}

void Observer::on_refused(const Event&, const EventId*, const Error*, const Duplicate*) {}

void StreamLogger::on_transition(const Transition& t) {
    std::ostream& o = *out_;
    o << "#" << t.sequence << " ";
    if (t.event)
        o << hrcplan::describe(*t.event) << id_note(t.id) << (t.replayed ? " (replayed)" : "");
    else
        o << "open";
    o << ":";
    if (t.outputs.empty())
        o << (t.replayed ? " acted on by the run that journalled it" : " nothing to do");
    for (std::size_t k = 0; k < t.outputs.size(); ++k)
        o << (k ? "; " : " ") << describe(t.outputs[k]);
    o << "\n";
}

void StreamLogger::on_refused(const Event& event, const EventId* id, const Error* error,
                              const Duplicate* duplicate) {
    std::ostream& o = *out_;
    o << "refused " << hrcplan::describe(event) << id_note(id) << ": "
      << (error       ? error->message
          : duplicate ? describe(Output{*duplicate})
                      : std::string())
      << "\n";
}

bool Cell::finished() const {
    return cur_ && hrcplan::finished(cur_->state);
}

std::vector<Output> Cell::report(const Step& step) const {
    std::vector<Output> out;
    const State& s = step.state;
    for (const Effect& e : step.effects) {
        switch (e.kind) {
        case EffectKind::bound_reached: {
            int bound = s.options().max_failures;
            out.push_back(FailureBound{bound, "the failure bound " + std::to_string(bound) +
                                                  " is reached: no recovery path is inserted "
                                                  "any more"});
            break;
        }
        case EffectKind::abandoned:
            out.push_back(Abandoned{std::string(node_name(s, e.task)), s.job().actor(e.actor).name,
                                    explain(s, e.task)});
            break;
        case EffectKind::recovered:
            out.push_back(
                Recovery{std::string(node_name(s, e.task)), std::string(node_name(s, e.serves))});
            break;
        case EffectKind::discarded:
            out.push_back(Discarded{std::string(node_name(s, e.task)), explain(s, e.task)});
            break;
        case EffectKind::started:
            out.push_back(Start{std::string(node_name(s, e.task)), s.job().actor(e.actor).name,
                                std::string(s.job().description(origin(s, e.task)))});
            break;
        case EffectKind::finished:
            out.push_back(Finished{std::string(s.job().id(s.job().final_task()))});
            break;
        case EffectKind::blocked:
            out.push_back(Blocked{e.why});
            break;
        }
    }
    return out;
}

namespace {
// the job text's SHA-256 as runtime::sha256_hex gives it: the journal's check that
// the job file did not change is only as good as this argument
bool is_sha256_hex(const std::string& s) {
    return s.size() == 64 && std::all_of(s.begin(), s.end(), [](char c) {
               return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
           });
}
Error bad_sha256(const std::string& s) {
    return Error{ErrorKind::bad_argument,
                 "the job's SHA-256 must be 64 lowercase hex digits (runtime::sha256_hex of "
                 "the job text), not \"" +
                     s.substr(0, 80) + "\""};
}
} // namespace

Expected<Cell> Cell::open(Job job, std::string job_sha256, CellOptions options,
                          Observer* observer) {
    if (!is_sha256_hex(job_sha256))
        return bad_sha256(job_sha256);
    std::optional<Journal> journal;
    if (options.resume && options.journal_path.empty())
        return Error{ErrorKind::journal_io, "resume needs a journal"};
    if (!options.journal_path.empty()) {
        auto j = Journal::open(options.journal_path, job, job_sha256, options.resume);
        if (!j.ok())
            return j.error();
        journal.emplace(std::move(j).value());
    }
    return open(std::move(job), std::move(job_sha256), std::move(options), std::move(journal),
                observer);
}

Expected<Cell> Cell::open(Job job_value, std::string job_sha256, CellOptions options,
                          std::optional<Journal> journal, Observer* observer) {
    if (!is_sha256_hex(job_sha256))
        return bad_sha256(job_sha256);
    Cell c(std::move(job_value));
    c.observer_ = observer;
    const Job& job = c.job_;
    if (journal && journal->job_sha256() != job_sha256)
        return Error{ErrorKind::journal_damaged, journal->path() +
                                                     " was opened for another text of job " +
                                                     std::string(job.name())};
    // a journal with something in it, opened to resume: its state is rebuilt
    const bool resumed = journal && journal->resumed() && !journal->fresh();
    if (resumed) {
        const JournalRead& r = journal->contents();
        if (options.scenario && !(*options.scenario == r.scenario))
            return Error{ErrorKind::scenario, "the journal goes on in its scenario (" +
                                                  describe(job, r.scenario) + "), not in " +
                                                  describe(job, *options.scenario)};
        c.scenario_ = r.scenario;
        c.max_failures_ = r.max_failures;
    } else {
        c.scenario_ = options.scenario ? *options.scenario : full_scenario(job);
        c.max_failures_ = options.max_failures;
    }
    auto started = start(job, c.scenario_, StartOptions{c.max_failures_});
    if (!started.ok())
        return Error{ErrorKind::scenario, started.error().message};
    if (journal && !resumed &&
        !journal->append(journal_header(job, job_sha256, c.scenario_, c.max_failures_).dump()))
        return Error{ErrorKind::journal_io,
                     "cannot write " + journal->path() + ": " + std::strerror(errno)};
    // the state before the first event
    c.cur_ = hrcplan::opening(started.value());
    if (resumed) {
        const JournalRead& r = journal->contents();
        const std::string& path = journal->path();
        for (const auto& entry : r.entries) {
            if (c.finished())
                return Error{ErrorKind::journal_damaged,
                             path + ":" + std::to_string(entry.line) +
                                 ": an event after the job was finished: the journal is damaged"};
            auto next = hrcplan::step(c.cur_->state, entry.event);
            if (!next.ok())
                return Error{ErrorKind::journal_damaged, path + ":" + std::to_string(entry.line) +
                                                             ": the journal does not replay: " +
                                                             hrcplan::describe(entry.event) + ": " +
                                                             next.error().message};
            Step after = std::move(next).value();
            ++c.accepted_;
            if (observer)
                observer->on_transition(Transition{c.accepted_,
                                                   &entry.event,
                                                   entry.id ? &*entry.id : nullptr,
                                                   &c.cur_->state,
                                                   &after,
                                                   {},
                                                   true});
            c.cur_ = std::move(after);
            if (entry.id)
                c.ids_.emplace(*entry.id, entry.event);
        }
        c.opening_.push_back(Resumed{r.entries.size()});
        const State& s = c.cur_->state;
        for (NodeId x = 0; x < s.node_count(); ++x)
            if (s.status(x) == Status::running)
                c.opening_.push_back(
                    Running{std::string(node_name(s, x)), job.actor(s.run(x).actor).name});
        if (c.finished())
            c.opening_.push_back(Finished{std::string(job.id(job.final_task()))});
        else if (auto why = blocked(s)) // as the run that stopped there said last
            c.opening_.push_back(Blocked{*why});
    } else {
        if (journal && journal->resumed()) // a resume of a journal with nothing in it
            c.opening_.push_back(Resumed{0});
        ScenarioChosen sc;
        for (ActorId a = 0; a < job.actor_count(); ++a) {
            if (c.scenario_.present[a])
                sc.present.push_back(job.actor(a).name);
            sc.levels.emplace_back(job.actor(a).name, c.scenario_.level[a]);
        }
        sc.description = describe(job, c.scenario_);
        c.opening_.push_back(std::move(sc));
        auto first = c.report(*c.cur_);
        c.opening_.insert(c.opening_.end(), first.begin(), first.end());
    }
    c.journal_ = std::move(journal);
    if (observer)
        observer->on_transition(
            Transition{c.accepted_, nullptr, nullptr, nullptr, &*c.cur_, c.opening_, false});
    return c;
}

Applied Cell::apply(const Event& event, std::optional<EventId> id) {
    const EventId* idp = id ? &*id : nullptr;
    auto refuse = [&](ErrorKind kind, std::string message) -> Applied {
        Error e{kind, std::move(message)};
        if (observer_)
            observer_->on_refused(event, idp, &e, nullptr);
        return e;
    };
    if (broken_)
        return refuse(ErrorKind::journal_io,
                      "the journal could not be written: the cell applies no event any more");
    if (id && id->string() && !valid_utf8(*id->string()))
        return refuse(ErrorKind::rejected, "the id is not UTF-8");
    if (id) {
        if (auto seen = ids_.find(*id); seen != ids_.end()) {
            // compared as values, so that no text is made of an event not applied
            if (to_json(seen->second) != to_json(event))
                return refuse(ErrorKind::id_reused,
                              "the id " + id->text() + " was already used for another event (" +
                                  to_json(seen->second).dump() + "): not applied");
            // delivered again (MQTT's QoS 1 is at least once): acknowledged, not applied
            Duplicate d{*id};
            if (observer_)
                observer_->on_refused(event, idp, nullptr, &d);
            return std::vector<Output>{std::move(d)};
        }
    }
    if (finished())
        return refuse(ErrorKind::finished, "the job is finished: no event applies any more");
    auto next = hrcplan::step(cur_->state, event);
    if (!next.ok())
        return refuse(ErrorKind::rejected, next.error().message);
    // accepted: on disk before it is acted on
    if (journal_) {
        auto entry = to_json(event);
        if (id)
            entry["id"] = to_json(*id);
        std::string payload;
        try {
            payload = entry.dump();
        } catch (const nlohmann::json::exception&) {
            return refuse(ErrorKind::rejected, "the event's names are not UTF-8");
        }
        if (!journal_->append(payload)) {
            std::string why = std::strerror(errno);
            broken_ = true;
            return refuse(ErrorKind::journal_io, "cannot write " + journal_->path() + ": " + why);
        }
    }
    std::vector<Output> out;
    if (id) {
        ids_.emplace(*id, event);
        out.push_back(Accepted{*id});
    }
    ++accepted_;
    Step after = std::move(next).value();
    auto rest = report(after);
    out.insert(out.end(), std::make_move_iterator(rest.begin()),
               std::make_move_iterator(rest.end()));
    if (observer_)
        observer_->on_transition(
            Transition{accepted_, &event, idp, &cur_->state, &after, out, false});
    cur_ = std::move(after);
    return out;
}

} // namespace hrcplan::runtime
