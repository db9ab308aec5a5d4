// Generators of well-formed jobs for the property tests (RapidCheck).
//
// A generated job is acyclic by construction (a task's precedence names only
// earlier tasks), its levels lie in the declared ranges, its recovery blocks chain
// their own tasks. With `feasible` set, every scenario of its space has a plan: the
// final task always has an alternative that the mandatory level-1 operator H0 and
// the mandatory robot R0 can reach, and recovery paths use only those two.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/print.hpp>

#include <rapidcheck.h>

#include <algorithm>
#include <ostream>
#include <string>
#include <vector>

namespace hrcplan::testing {

struct GenOptions {
    int min_tasks = 1;
    int max_tasks = 40;
    bool feasible = false;
    bool recovery = true;
    /// Every task is named by at most one precedence: alternatives share no task.
    bool tree = false;
    /// One task in `recovery_every` gets a recovery section.
    int recovery_every = 6;
    /// `|` in precedence formulas; without, `feasible` jobs use only the
    /// mandatory actors at level 1 (no alternative to fall back on).
    bool choices = true;
    /// Recovery paths of every shape: chains, a fork (two exits), a diamond,
    /// independent tasks; otherwise chains of one or two.
    bool block_shapes = false;
    /// The first task always gets a recovery section (its formula is `true`).
    bool recover_first = false;
};

/// A generated job spec and the job built from it.
struct GeneratedJob {
    JobSpec spec;
    Job job;
};

namespace detail {

struct ActorInfo {
    std::string name;
    ActorKind kind;
    int min_level, max_level;
    bool optional;
};

/// With `consume`, a task picked is taken out of `earlier` (tree-shaped jobs).
inline FormulaSpec gen_formula(std::vector<std::string>& earlier, int depth, bool consume = false,
                               bool choices = true) {
    int choice = *rc::gen::inRange(0, depth > 0 ? (choices ? 10 : 9) : 7);
    if (earlier.empty() || choice == 0)
        return FormulaSpec::truth();
    if (choice < 7) {
        auto i = *rc::gen::inRange<std::size_t>(0, earlier.size());
        FormulaSpec f = FormulaSpec::ref(earlier[i]);
        if (consume)
            earlier.erase(earlier.begin() + static_cast<std::ptrdiff_t>(i));
        return f;
    }
    int n = *rc::gen::inRange(2, 4);
    std::vector<FormulaSpec> ops;
    for (int k = 0; k < n; ++k)
        ops.push_back(gen_formula(earlier, depth - 1, consume, choices));
    return choice < 9 ? FormulaSpec::all(std::move(ops)) : FormulaSpec::any(std::move(ops));
}

// A recovery block's precedence by shape, its tasks named PREFIX0, PREFIX1, ...:
// 0 a chain, 1 a fork from the first, 2 a diamond (0 -> 1, 2 -> 3), 3 independent.
inline void wire_block(std::vector<TaskSpec>& b, const std::string& prefix, int shape) {
    auto name = [&](std::size_t j) { return prefix + std::to_string(j); };
    for (std::size_t j = 1; j < b.size(); ++j)
        if (shape == 0)
            b[j].after = FormulaSpec::ref(name(j - 1));
        else if (shape == 1 || (shape == 2 && j < 3))
            b[j].after = FormulaSpec::ref(name(0));
    if (shape == 2)
        b[3].after = FormulaSpec::all({FormulaSpec::ref(name(1)), FormulaSpec::ref(name(2))});
}

inline TaskSpec gen_task(const std::string& id, const std::vector<ActorInfo>& actors,
                         std::vector<std::string> earlier, bool safe_only,
                         std::vector<std::string>* pool = nullptr, bool choices = true) {
    TaskSpec t;
    t.id = id;
    t.description = "Task " + id;
    std::vector<std::size_t> candidates;
    for (std::size_t a = 0; a < actors.size(); ++a)
        if (!safe_only || !actors[a].optional)
            candidates.push_back(a);
    int who = *rc::gen::inRange(0, 6);
    int max_level = 1;
    if (who == 0) {
        t.who.any = true;
        t.who.kind = ActorKind::human;
        for (const auto& a : actors)
            if (a.kind == ActorKind::human && (!safe_only || !a.optional))
                max_level = std::max(max_level, a.max_level);
    } else if (who == 1) {
        t.who.any = true;
        t.who.kind = ActorKind::robot;
    } else {
        const ActorInfo& a =
            actors[candidates[*rc::gen::inRange<std::size_t>(0, candidates.size())]];
        t.who.actor = a.name;
        if (a.kind == ActorKind::human)
            max_level = a.max_level;
        else
            max_level = 0;
    }
    if (safe_only)
        max_level = max_level > 0 ? 1 : 0;
    if (max_level > 0 && *rc::gen::inRange(0, 3) == 0)
        t.level = *rc::gen::inRange(1, max_level + 1);
    if (*rc::gen::inRange(0, 3) == 0)
        t.duration = *rc::gen::inRange(0, 20) / 2.0;
    if (*rc::gen::inRange(0, 4) == 0) {
        static const char* names[] = {"fixture", "press", "station"};
        int k = *rc::gen::inRange(1, 3);
        for (int r = 0; r < k; ++r)
            t.uses.push_back(names[(r + *rc::gen::inRange(0, 3)) % 3]);
        std::sort(t.uses.begin(), t.uses.end());
        t.uses.erase(std::unique(t.uses.begin(), t.uses.end()), t.uses.end());
    }
    if (pool && !pool->empty())
        t.after = gen_formula(*pool, 2, true, choices);
    else if (!pool && !earlier.empty())
        t.after = gen_formula(earlier, 2, false, choices);
    return t;
}

} // namespace detail

/// Actors H0 (human, mandatory, min level 1) and R0 (robot, mandatory) always;
/// possibly H1 (human) and R1 (robot), optional or not.
inline std::vector<detail::ActorInfo> gen_actors() {
    std::vector<detail::ActorInfo> actors;
    actors.push_back({"H0", ActorKind::human, 1, *rc::gen::inRange(1, 4), false});
    actors.push_back({"R0", ActorKind::robot, 1, 1, false});
    if (*rc::gen::inRange(0, 2))
        actors.push_back(
            {"H1", ActorKind::human, *rc::gen::inRange(1, 3), 3, *rc::gen::arbitrary<bool>()});
    if (*rc::gen::inRange(0, 2))
        actors.push_back({"R1", ActorKind::robot, 1, 1, *rc::gen::arbitrary<bool>()});
    return actors;
}

inline JobSpec gen_job_spec(const GenOptions& o) {
    JobSpec spec;
    spec.name = "generated";
    auto actors = gen_actors();
    for (const auto& a : actors) {
        ActorSpec s;
        s.name = a.name;
        s.kind = a.kind;
        if (a.kind == ActorKind::human && (a.min_level != 1 || a.max_level != 1))
            s.levels = std::pair{a.min_level, a.max_level};
        s.optional = a.optional;
        spec.actors.push_back(s);
    }
    int n = *rc::gen::inRange(o.min_tasks, o.max_tasks + 1);
    // without choices, a feasible job has nothing to fall back on: every task is
    // for the mandatory actors at level 1
    const bool all_safe = o.feasible && !o.choices;
    std::vector<std::string> earlier, unused;
    for (int i = 0; i < n; ++i) {
        std::string id = "T" + std::to_string(i + 1);
        TaskSpec t =
            detail::gen_task(id, actors, earlier, all_safe, o.tree ? &unused : nullptr, o.choices);
        bool last = i == n - 1;
        bool recover = o.recovery && !last &&
                       (*rc::gen::inRange(0, o.recovery_every) == 0 || (o.recover_first && i == 0));
        if (recover) {
            t.has_recovery = true;
            t.retries = *rc::gen::inRange(0, 3);
            auto block = [&](const char* prefix) {
                std::vector<TaskSpec> b;
                auto task = [&](int j) {
                    TaskSpec r = detail::gen_task(std::string(prefix) + std::to_string(j), actors,
                                                  {}, o.feasible);
                    r.after.reset();
                    return r;
                };
                // 0 chain, 1 fork (two exits), 2 diamond, 3 independent tasks
                int shape = o.block_shapes ? *rc::gen::inRange(0, 4) : 0;
                int k = shape == 0   ? *rc::gen::inRange(1, o.block_shapes ? 4 : 3)
                        : shape == 2 ? 4
                                     : 3;
                for (int j = 0; j < k; ++j)
                    b.push_back(task(j));
                detail::wire_block(b, prefix, shape);
                return b;
            };
            int which = *rc::gen::inRange(0, 3);
            if (which != 1)
                t.restore = block("r");
            if (which != 0)
                t.correct = block("c");
        }
        if (last) {
            t.final = true;
            if (o.feasible && all_safe) { // the final task itself for the mandatory operator
                t.who = WhoSpec{};
                t.who.actor = "H0";
                t.level.reset();
            } else if (o.feasible) { // an alternative that the poorest scenario can always take
                t.who = WhoSpec{};
                t.who.actor = "H0";
                t.level.reset();
                TaskSpec safe = detail::gen_task("S" + std::to_string(i + 1), actors, {}, true);
                std::vector<FormulaSpec> ops;
                if (t.after)
                    ops.push_back(*t.after);
                ops.push_back(FormulaSpec::ref(safe.id));
                spec.tasks.push_back(std::move(safe));
                t.after = FormulaSpec::any(std::move(ops));
            }
        }
        earlier.push_back(id);
        unused.push_back(id);
        spec.tasks.push_back(std::move(t));
    }
    return spec;
}

/// A generated, valid job (the generator never produces an invalid spec; a
/// failure to build is a bug in the generator or the builder, and fails loudly).
/// RapidCheck's inRange scales with the size, which at small sizes would make
/// every choice its first option; jobs are generated at full size instead (their
/// number of tasks is drawn from the options' range) and shrink as usual.
inline rc::Gen<GeneratedJob> gen_job(GenOptions o = {}) {
    return rc::gen::resize(rc::kNominalSize, rc::gen::exec([o] {
                               JobSpec spec = gen_job_spec(o);
                               Diagnostics d;
                               auto job = build_job(spec, d);
                               RC_ASSERT(!d.has_errors());
                               RC_ASSERT(job.has_value());
                               return GeneratedJob{std::move(spec), std::move(*job)};
                           }));
}

// ------------------------------------------------ jobs that reach the rules
//
// The general generator seldom meets the states where the rules of
// docs/semantics.md matter (issue 16): tasks carry a level a third of the time,
// there is seldom more than one human, recovery blocks are chains, and the final
// task always stays reachable. gen_rules_job() builds jobs of stages instead, each
// a choice point whose alternatives start with human tasks of distinct levels
// (1, 2, 3 shuffled), sometimes a robot's way, with shared tasks between the
// alternatives (a common prefix, one alternative building on another's first
// task, a task that is also needed under `&` elsewhere), alternatives that need
// the optional robot (so that the final task becomes unreachable when it is
// absent or lost), and recovery blocks of every shape, some taken by the optional
// actors (so that losses hit recovery copies). Three humans H0 (mandatory), H1
// and H2 (optional), each of levels 1..3; robots R0 (mandatory) and R1 (optional).

namespace detail {
inline WhoSpec who_any(ActorKind k) {
    WhoSpec w;
    w.any = true;
    w.kind = k;
    return w;
}
inline WhoSpec who_named(const std::string& a) {
    WhoSpec w;
    w.actor = a;
    return w;
}
} // namespace detail

inline JobSpec gen_rules_job_spec() {
    using detail::who_any;
    using detail::who_named;
    JobSpec spec;
    spec.name = "rules";
    auto actor = [&](const std::string& name, ActorKind k, bool optional) {
        ActorSpec a;
        a.name = name;
        a.kind = k;
        if (k == ActorKind::human)
            a.levels = std::pair{1, 3};
        a.optional = optional;
        spec.actors.push_back(a);
    };
    actor("H0", ActorKind::human, false);
    actor("R0", ActorKind::robot, false);
    bool h1 = *rc::gen::inRange(0, 5) != 0;
    if (h1)
        actor("H1", ActorKind::human, true);
    bool h2 = h1 && *rc::gen::inRange(0, 3) == 0;
    if (h2)
        actor("H2", ActorKind::human, true);
    actor("R1", ActorKind::robot, true);
    int counter = 0;
    auto fresh = [&](const char* p) { return std::string(p) + std::to_string(++counter); };
    // a recovery block of some shape: 0 chain, 1 fork, 2 diamond, 3 independent
    auto block = [&](const char* prefix) {
        int shape = *rc::gen::inRange(0, 4);
        int k = shape == 0 ? *rc::gen::inRange(1, 4) : shape == 2 ? 4 : *rc::gen::inRange(2, 4);
        std::vector<TaskSpec> b;
        for (int j = 0; j < k; ++j) {
            TaskSpec r;
            r.id = std::string(prefix) + std::to_string(j);
            r.description = "Recover " + r.id;
            switch (*rc::gen::inRange(0, 7)) {
            case 0:
                r.who = who_named("R1");
                break;
            case 1:
                r.who = who_named(h1 ? "H1" : "H0");
                break;
            case 2:
                r.who = who_named("R0");
                break;
            default:
                r.who = who_any(ActorKind::human);
            }
            b.push_back(std::move(r));
        }
        detail::wire_block(b, prefix, shape);
        return b;
    };
    auto maybe_recovery = [&](TaskSpec& t, int one_in) {
        if (*rc::gen::inRange(0, one_in) != 0)
            return;
        t.has_recovery = true;
        t.retries = *rc::gen::inRange(0, 3);
        int which = *rc::gen::inRange(0, 3);
        if (which != 1)
            t.restore = block("r");
        if (which != 0)
            t.correct = block("c");
    };
    auto task = [&](const std::string& id, WhoSpec who, std::optional<FormulaSpec> after) {
        TaskSpec t;
        t.id = id;
        t.description = "Task " + id;
        t.who = std::move(who);
        t.after = std::move(after);
        if (*rc::gen::inRange(0, 3) == 0)
            t.duration = *rc::gen::inRange(1, 10);
        if (*rc::gen::inRange(0, 3) == 0)
            t.uses.push_back(*rc::gen::inRange(0, 2) ? "fixture" : "press");
        return t;
    };
    std::vector<FormulaSpec> final_needs;
    int stages = *rc::gen::inRange(1, 4);
    for (int s = 0; s < stages; ++s) {
        std::optional<FormulaSpec> prefix;
        if (*rc::gen::inRange(0, 2) == 0) { // a common prefix: shared by every alternative
            TaskSpec p = task(fresh("P"),
                              *rc::gen::inRange(0, 2) ? who_any(ActorKind::human) : who_named("R0"),
                              std::nullopt);
            maybe_recovery(p, 3);
            prefix = FormulaSpec::ref(p.id);
            spec.tasks.push_back(std::move(p));
        }
        int k = *rc::gen::inRange(2, 4);
        std::vector<int> levels{1, 2, 3};
        for (int i = 2; i > 0; --i)
            std::swap(levels[static_cast<std::size_t>(i)],
                      levels[static_cast<std::size_t>(*rc::gen::inRange(0, i + 1))]);
        std::vector<FormulaSpec> alternatives;
        std::vector<std::string> firsts;
        // a robot task beside the stage that holds the press, which some ways need:
        // a better-suited way can be ready while its resource is busy
        bool press_stage = *rc::gen::inRange(0, 3) == 0;
        if (press_stage) {
            TaskSpec w = task(fresh("W"), who_named("R0"), prefix);
            w.uses = {"press"};
            final_needs.push_back(FormulaSpec::ref(w.id));
            spec.tasks.push_back(std::move(w));
        }
        // a task that every way names directly: shared, so no start decides the
        // choice, and needed through each way (or all of them, when none is achievable)
        std::optional<std::string> common;
        if (*rc::gen::inRange(0, 4) == 0) {
            TaskSpec m =
                task(fresh("S"),
                     *rc::gen::inRange(0, 2) ? who_any(ActorKind::human) : who_named("R0"), prefix);
            common = m.id;
            spec.tasks.push_back(std::move(m));
        }
        for (int j = 0; j < k; ++j) {
            bool robot_way = *rc::gen::inRange(0, 5) == 0;
            std::optional<FormulaSpec> after = prefix;
            if (j > 0 && *rc::gen::inRange(0, 4) ==
                             0) // builds on the first alternative's first task: shared
                after = FormulaSpec::ref(firsts[0]);
            TaskSpec a = task(fresh("A"),
                              robot_way ? who_named(*rc::gen::inRange(0, 2) ? "R1" : "R0")
                                        : who_any(ActorKind::human),
                              after);
            if (!robot_way)
                a.level = levels[static_cast<std::size_t>(j)];
            if (press_stage && a.uses.empty() && *rc::gen::inRange(0, 2) == 0)
                a.uses.push_back("press");
            maybe_recovery(a, 2);
            firsts.push_back(a.id);
            std::string last = a.id;
            spec.tasks.push_back(std::move(a));
            if (*rc::gen::inRange(0, 3) == 0) { // a second task on this way
                TaskSpec b =
                    task(fresh("B"),
                         *rc::gen::inRange(0, 2) ? who_any(ActorKind::human) : who_named("R0"),
                         FormulaSpec::ref(last));
                maybe_recovery(b, 4);
                last = b.id;
                spec.tasks.push_back(std::move(b));
            }
            FormulaSpec alt = FormulaSpec::ref(last);
            if (common)
                alt = FormulaSpec::all({alt, FormulaSpec::ref(*common)});
            if (*rc::gen::inRange(0, 4) == 0) { // this way also needs the optional robot
                TaskSpec z = task(fresh("Z"), who_named("R1"), std::nullopt);
                alt = FormulaSpec::all({alt, FormulaSpec::ref(z.id)});
                spec.tasks.push_back(std::move(z));
            }
            alternatives.push_back(std::move(alt));
        }
        TaskSpec c =
            task(fresh("C"), *rc::gen::inRange(0, 2) ? who_any(ActorKind::human) : who_named("R0"),
                 FormulaSpec::any(std::move(alternatives)));
        maybe_recovery(c, 4);
        final_needs.push_back(FormulaSpec::ref(c.id));
        spec.tasks.push_back(std::move(c));
        if (*rc::gen::inRange(0, 3) == 0) { // the first way's first task is also needed under `&`
            TaskSpec y = task(fresh("Y"), who_any(ActorKind::human), FormulaSpec::ref(firsts[0]));
            final_needs.push_back(FormulaSpec::ref(y.id));
            spec.tasks.push_back(std::move(y));
        }
    }
    // a cycle of level-rule waits (docs/semantics.md 7, the waiver): X1 waits for
    // the better-suited X2, X2 for X3, and X3 needs X1 by precedence; an operator
    // at level 3 alone can start neither until the rule is waived
    if (*rc::gen::inRange(0, 3) == 0) {
        TaskSpec x1 = task(fresh("X"), who_any(ActorKind::human), std::nullopt);
        TaskSpec x2 = task(fresh("X"), who_any(ActorKind::human), std::nullopt);
        x2.level = 2;
        TaskSpec x3 = task(fresh("X"), who_any(ActorKind::human), FormulaSpec::ref(x1.id));
        x3.level = 3;
        TaskSpec o1 = task(fresh("O"), who_named("R0"),
                           FormulaSpec::any({FormulaSpec::ref(x1.id), FormulaSpec::ref(x2.id)}));
        TaskSpec o2 = task(
            fresh("O"), who_named("R0"),
            FormulaSpec::any({FormulaSpec::all({FormulaSpec::ref(x2.id), FormulaSpec::ref(x1.id)}),
                              FormulaSpec::ref(x3.id)}));
        final_needs.push_back(FormulaSpec::ref(o1.id));
        final_needs.push_back(FormulaSpec::ref(o2.id));
        for (TaskSpec* t : {&x1, &x2, &x3, &o1, &o2})
            spec.tasks.push_back(std::move(*t));
    }
    // a choice decided by a start whose owner then starts by the other way: V (the
    // optional robot's) starts first and decides `U | V` of K for V; U, needed by
    // Y anyway, is done first, so K starts while V runs; V's failure or R1's loss
    // then leaves a running owner with a decided way that cannot be achieved,
    // which normalization must leave as it is
    if (*rc::gen::inRange(0, 3) == 0) {
        TaskSpec v = task(fresh("V"), who_named("R1"), std::nullopt);
        TaskSpec u = task(fresh("U"), who_any(ActorKind::human), std::nullopt);
        TaskSpec k = task(fresh("K"), who_named("R0"),
                          FormulaSpec::any({FormulaSpec::ref(u.id), FormulaSpec::ref(v.id)}));
        TaskSpec y = task(fresh("Y"), who_any(ActorKind::human), FormulaSpec::ref(u.id));
        final_needs.push_back(FormulaSpec::ref(k.id));
        final_needs.push_back(FormulaSpec::ref(y.id));
        for (TaskSpec* t : {&v, &u, &k, &y})
            spec.tasks.push_back(std::move(*t));
    }
    TaskSpec f =
        task("F", who_named("H0"),
             final_needs.size() == 1 ? final_needs[0] : FormulaSpec::all(std::move(final_needs)));
    f.final = true;
    spec.tasks.push_back(std::move(f));
    return spec;
}

inline rc::Gen<GeneratedJob> gen_rules_job() {
    return rc::gen::resize(rc::kNominalSize, rc::gen::exec([] {
                               JobSpec spec = gen_rules_job_spec();
                               Diagnostics d;
                               auto job = build_job(spec, d);
                               RC_ASSERT(!d.has_errors());
                               RC_ASSERT(job.has_value());
                               return GeneratedJob{std::move(spec), std::move(*job)};
                           }));
}

/// The property tests' mix: general feasible jobs (with recovery blocks of every
/// shape) and, more often, jobs that reach the rules.
inline rc::Gen<GeneratedJob> gen_mixed_job(int max_tasks = 60) {
    GenOptions o;
    o.max_tasks = max_tasks;
    o.feasible = true;
    o.recovery_every = 3;
    o.block_shapes = true;
    return rc::gen::weightedOneOf<GeneratedJob>({{2, gen_job(o)}, {3, gen_rules_job()}});
}

} // namespace hrcplan::testing

namespace rc {
template <> struct Arbitrary<hrcplan::testing::GeneratedJob> {
    static Gen<hrcplan::testing::GeneratedJob> arbitrary() { return hrcplan::testing::gen_job(); }
};
} // namespace rc

namespace hrcplan::testing {
/// Counterexamples print as job text.
inline void showValue(const GeneratedJob& g, std::ostream& os) {
    os << "\n" << print(g.job);
}
} // namespace hrcplan::testing
