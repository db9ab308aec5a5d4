#include <hrcplan/scenario.hpp>

#include <limits>

namespace hrcplan {

Scenario full_scenario(const Job& job) {
    Scenario s;
    s.present.assign(job.actor_count(), true);
    s.level.resize(job.actor_count());
    for (ActorId a = 0; a < job.actor_count(); ++a)
        s.level[a] = job.actor(a).max_level;
    return s;
}

bool can_take(const Job& job, TaskId t, ActorId a, const Scenario& s) {
    if (a >= s.present.size() || !s.present[a])
        return false;
    const Actor& actor = job.actor(a);
    Who w = job.who(t);
    switch (w.kind) {
    case Who::Kind::actor:
        if (w.actor != a)
            return false;
        break;
    case Who::Kind::any_human:
        if (actor.kind != ActorKind::human)
            return false;
        break;
    case Who::Kind::any_robot:
        if (actor.kind != ActorKind::robot)
            return false;
        break;
    }
    return actor.kind == ActorKind::robot || s.level[a] >= job.level(t);
}

bool admissible(const Job& job, TaskId t, const Scenario& s) {
    Who w = job.who(t);
    if (w.kind == Who::Kind::actor)
        return can_take(job, t, w.actor, s);
    for (ActorId a = 0; a < job.actor_count(); ++a)
        if (can_take(job, t, a, s))
            return true;
    return false;
}

std::string inadmissible_reason(const Job& job, TaskId t, const Scenario& s) {
    if (admissible(job, t, s))
        return {};
    std::string id = job.qualified_id(t);
    Who w = job.who(t);
    std::string level = std::to_string(job.level(t));
    switch (w.kind) {
    case Who::Kind::actor:
        if (!s.present[w.actor])
            return id + " needs " + job.actor(w.actor).name + " (absent)";
        return id + " needs level " + level;
    case Who::Kind::any_human: {
        bool any_present = false;
        for (ActorId a : job.humans())
            any_present = any_present || s.present[a];
        if (!any_present)
            return id + " needs a human (none present)";
        return id + " needs a human at level " + level;
    }
    case Who::Kind::any_robot:
        return id + " needs a robot (none present)";
    }
    return id + " cannot be taken";
}

std::string describe(const Job& job, const Scenario& s) {
    std::string absent, levels;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        if (!s.present[a]) {
            absent += (absent.empty() ? "" : ", ") + actor.name;
        } else if (actor.kind == ActorKind::human) {
            levels += (levels.empty() ? "" : ", ") + actor.name + " at level " +
                      std::to_string(s.level[a]);
        }
    }
    std::string out;
    if (!absent.empty())
        out = "without " + absent;
    if (!levels.empty())
        out += (out.empty() ? "" : ", ") + levels;
    if (out.empty())
        out = "with every actor";
    return out;
}

bool in_space(const Job& job, const Scenario& s) {
    if (s.present.size() != job.actor_count() || s.level.size() != job.actor_count())
        return false;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        if (!s.present[a] && !actor.optional)
            return false;
        if (s.present[a] && actor.kind == ActorKind::human &&
            (s.level[a] < actor.min_level || s.level[a] > actor.max_level))
            return false;
    }
    return true;
}

std::size_t scenario_space_size(const Job& job) {
    std::size_t n = 1;
    constexpr auto cap = std::numeric_limits<std::size_t>::max();
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        std::size_t choices = actor.kind == ActorKind::human
                                  ? static_cast<std::size_t>(actor.max_level - actor.min_level + 1)
                                  : 1;
        if (actor.optional)
            choices += 1;
        if (n > cap / choices)
            return cap;
        n *= choices;
    }
    return n;
}

std::vector<Scenario> scenario_space(const Job& job, std::size_t limit) {
    std::vector<Scenario> out;
    if (scenario_space_size(job) > limit)
        return out;
    // Odometer over actors; per actor the options richest first: present at the
    // top level down to the bottom level, then absent.
    std::size_t n = job.actor_count();
    std::vector<int> option(n, 0);
    auto options = [&](ActorId a) {
        const Actor& actor = job.actor(a);
        int k = actor.kind == ActorKind::human ? actor.max_level - actor.min_level + 1 : 1;
        return k + (actor.optional ? 1 : 0);
    };
    for (;;) {
        Scenario s = full_scenario(job);
        for (ActorId a = 0; a < n; ++a) {
            const Actor& actor = job.actor(a);
            int levels = actor.kind == ActorKind::human ? actor.max_level - actor.min_level + 1 : 1;
            if (option[a] >= levels) {
                s.present[a] = false;
                s.level[a] = actor.min_level;
            } else {
                s.level[a] =
                    actor.kind == ActorKind::human ? actor.max_level - option[a] : actor.max_level;
            }
        }
        out.push_back(std::move(s));
        std::size_t a = n;
        while (a > 0) {
            --a;
            if (++option[a] < options(static_cast<ActorId>(a)))
                break;
            option[a] = 0;
            if (a == 0)
                return out;
        }
        if (n == 0)
            return out;
    }
}

bool dominated_by(const Job& job, const Scenario& a, const Scenario& b) {
    for (ActorId x = 0; x < job.actor_count(); ++x) {
        if (a.present[x] && !b.present[x])
            return false;
        if (a.present[x] && b.present[x] && job.actor(x).kind == ActorKind::human &&
            a.level[x] > b.level[x])
            return false;
    }
    return true;
}

} // namespace hrcplan
