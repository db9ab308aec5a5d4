// The fluent builder (builder.hpp): a JobSpec assembled in C++, then build_job.
// It lives above the grammar (a precedence given as text is parsed), so that the
// core (build_job) never calls the parser: lib/parse depends on lib/core, not
// the other way round.
#include <hrcplan/builder.hpp>
#include <hrcplan/parse.hpp>

namespace hrcplan {

TaskDef::TaskDef(std::string id, std::string description, std::string_view who) {
    spec_.id = std::move(id);
    spec_.description = std::move(description);
    if (who == "any human" || who == "any robot") {
        spec_.who.any = true;
        spec_.who.kind = who == "any human" ? ActorKind::human : ActorKind::robot;
    } else {
        spec_.who.actor = std::string(who);
    }
}

TaskDef& TaskDef::after(FormulaSpec f) {
    spec_.after = std::move(f);
    return *this;
}

TaskDef& TaskDef::after(std::string_view f) {
    Diagnostics d;
    if (auto parsed = parse_formula(f, d)) {
        spec_.after = std::move(*parsed);
    } else {
        for (auto item : d.items()) {
            item.message = "in the precedence of " + spec_.id + " (\"" + std::string(f) +
                           "\"): " + item.message;
            item.pos = {};
            pending_.add(std::move(item));
        }
    }
    return *this;
}

TaskDef& TaskDef::level(int l) {
    spec_.level = l;
    return *this;
}
TaskDef& TaskDef::duration(double d) {
    spec_.duration = d;
    return *this;
}
TaskDef& TaskDef::uses(std::vector<std::string> resources) {
    spec_.uses = std::move(resources);
    return *this;
}
TaskDef& TaskDef::retries(int n) {
    spec_.retries = n;
    return *this;
}
TaskDef& TaskDef::final(bool f) {
    spec_.final = f;
    return *this;
}

TaskDef& TaskDef::restore(std::vector<TaskDef> tasks) {
    spec_.has_recovery = true;
    spec_.restore.emplace();
    for (auto& t : tasks) {
        pending_.append(t.pending_);
        spec_.restore->push_back(std::move(t.spec_));
    }
    return *this;
}

TaskDef& TaskDef::correct(std::vector<TaskDef> tasks) {
    spec_.has_recovery = true;
    spec_.correct.emplace();
    for (auto& t : tasks) {
        pending_.append(t.pending_);
        spec_.correct->push_back(std::move(t.spec_));
    }
    return *this;
}

JobBuilder::JobBuilder(std::string name) {
    spec_.name = std::move(name);
}

JobBuilder& JobBuilder::human(std::string name, int min_level, int max_level, bool optional) {
    ActorSpec a;
    a.name = std::move(name);
    a.kind = ActorKind::human;
    if (min_level != 1 || max_level != 1)
        a.levels = std::pair{min_level, max_level};
    a.optional = optional;
    spec_.actors.push_back(std::move(a));
    return *this;
}

JobBuilder& JobBuilder::robot(std::string name, bool optional) {
    ActorSpec a;
    a.name = std::move(name);
    a.kind = ActorKind::robot;
    a.optional = optional;
    spec_.actors.push_back(std::move(a));
    return *this;
}

JobBuilder& JobBuilder::task(TaskDef t) {
    pending_.append(t.pending_);
    spec_.tasks.push_back(std::move(t.spec_));
    return *this;
}

BuildResult JobBuilder::build() const {
    BuildResult result;
    result.diagnostics = pending_;
    auto job = build_job(spec_, result.diagnostics);
    if (!result.diagnostics.has_errors())
        result.job = std::move(job);
    return result;
}

} // namespace hrcplan
