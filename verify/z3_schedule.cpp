// The Z3 encoding of docs/semantics.md#15-the-z3-encoding-in-brief. Per task t: x_t (t is in the
// schedule), s_t (its start), e_t = s_t + d_t; per candidate actor a: on_{t,a}.
// Everything stays in difference logic (docs/cli.md#the-timed-encoding-schedule-and-replay):
// precedence reads a ref u as (x_u and e_u <= s_t), and each actor and resource runs one
// task at a time.
#include <hrcplan/print.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <z3++.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace hrcplan::verify {

namespace {

constexpr double scale = 1000; // durations in thousandths: integers for QF_IDL

using Clock = std::chrono::steady_clock;

class Encoding {
  public:
    /// Stops early, out_of_time() true, when the deadline passes while it encodes
    /// (the actors' and resources' pairs are quadratic: seconds at 1,000 tasks).
    Encoding(const Job& job, const Scenario& s, z3::context& c,
             Clock::time_point deadline = Clock::time_point::max())
        : job_(job), s_(s), c_(c), deadline_(deadline) {
        const std::size_t n = job.top_level_count();
        for (TaskId t = 0; t < n; ++t) {
            std::string id(job.id(t));
            x_.push_back(c.bool_const(("x_" + id).c_str()));
            start_.push_back(c.int_const(("s_" + id).c_str()));
            duration_.push_back(static_cast<std::int64_t>(std::llround(job.duration(t) * scale)));
        }
        encode_plan();
        encode_precedence();
        encode_admissibility();
        encode_actors();
        if (!out_of_time_)
            encode_resources();
        encode_durations();
    }

    /// The deadline passed before the encoding was whole: no query may be asked.
    bool out_of_time() const { return out_of_time_; }

    /// Named assertions: the name says, in the job's words, what rule it is.
    const std::vector<std::pair<z3::expr, std::string>>& assertions() const { return assertions_; }
    z3::expr end(TaskId t) const { return start_[t] + c_.int_val(duration_[t]); }
    const z3::expr& in_plan(TaskId t) const { return x_[t]; }
    const z3::expr& start(TaskId t) const { return start_[t]; }
    const std::vector<std::pair<ActorId, z3::expr>>& candidates(TaskId t) const {
        return on_.at(t);
    }

  private:
    void add(z3::expr e, std::string name) {
        assertions_.emplace_back(std::move(e), std::move(name));
    }

    void encode_plan() {
        TaskId f = job_.final_task();
        add(x_[f], "the final task " + std::string(job_.id(f)) + " must be done");
    }

    z3::expr formula(FormulaView f, TaskId t) {
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return c_.bool_val(true);
        case FormulaView::Kind::ref:
            return x_[f.task()] && end(f.task()) <= start_[t];
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            z3::expr_vector ops(c_);
            for (FormulaView op : f)
                ops.push_back(formula(op, t));
            return f.kind() == FormulaView::Kind::all ? z3::mk_and(ops) : z3::mk_or(ops);
        }
        }
        return c_.bool_val(true);
    }

    void encode_precedence() {
        for (TaskId t = 0; t < job_.top_level_count(); ++t)
            if (job_.precedence(t).kind() != FormulaView::Kind::truth)
                add(z3::implies(x_[t], formula(job_.precedence(t), t)),
                    std::string(job_.id(t)) + " comes after " +
                        print_formula(job_, job_.precedence(t)));
    }

    // Who can take t in the scenario: present, the right actor or kind, level high enough.
    void encode_admissibility() {
        for (TaskId t = 0; t < job_.top_level_count(); ++t) {
            std::string id(job_.id(t));
            auto& on = on_[t];
            for (ActorId a = 0; a < job_.actor_count(); ++a)
                if (can_take(job_, t, a, s_))
                    on.emplace_back(a,
                                    c_.bool_const(("on_" + id + "_" + job_.actor(a).name).c_str()));
            if (on.empty()) {
                add(!x_[t], inadmissible_reason(job_, t, s_));
                continue;
            }
            z3::expr_vector any(c_);
            for (auto& [a, v] : on) {
                any.push_back(v);
                add(z3::implies(v, x_[t]), id + " runs on an actor only when scheduled");
            }
            add(z3::implies(x_[t], z3::mk_or(any)), id + " has an actor");
            for (std::size_t i = 0; i < on.size(); ++i)
                for (std::size_t j = i + 1; j < on.size(); ++j)
                    add(!(on[i].second && on[j].second), id + " has one actor");
        }
    }

    // u must end before t starts whenever t runs: u is under `&`s only in φ_t
    // (transitively). Such pairs need no no-overlap constraint
    // (docs/semantics.md#15-the-z3-encoding-in-brief).
    bool ordered(TaskId t, TaskId u) {
        if (required_.empty()) {
            const std::size_t n = job_.top_level_count();
            required_.assign(n, std::vector<bool>(n, false));
            for (TaskId v : job_.topological_order()) {
                std::vector<FormulaView> stack{job_.precedence(v)};
                while (!stack.empty()) {
                    FormulaView f = stack.back();
                    stack.pop_back();
                    if (f.is_ref()) {
                        required_[v][f.task()] = true;
                        for (TaskId w = 0; w < n; ++w)
                            if (required_[f.task()][w])
                                required_[v][w] = true;
                    } else if (f.kind() == FormulaView::Kind::all) {
                        for (FormulaView op : f)
                            stack.push_back(op);
                    }
                }
            }
        }
        return required_[t][u] || required_[u][t];
    }

    void no_overlap(TaskId t, TaskId u, const z3::expr& both, const std::string& what) {
        if (ordered(t, u))
            return;
        add(z3::implies(both, end(t) <= start_[u] || end(u) <= start_[t]), what);
    }

    // checked once per task of the quadratic loops: a clock read per row is nothing
    bool past_deadline() {
        if (deadline_ != Clock::time_point::max() && Clock::now() >= deadline_)
            out_of_time_ = true;
        return out_of_time_;
    }

    void encode_actors() {
        const std::size_t n = job_.top_level_count();
        for (TaskId t = 0; t < n && !past_deadline(); ++t)
            for (TaskId u = t + 1; u < n; ++u)
                for (auto& [a, vt] : on_[t])
                    for (auto& [b, vu] : on_[u])
                        if (a == b)
                            no_overlap(t, u, vt && vu,
                                       job_.actor(a).name + " does one task at a time");
    }

    void encode_resources() {
        const std::size_t n = job_.top_level_count();
        for (TaskId t = 0; t < n && !past_deadline(); ++t)
            for (TaskId u = t + 1; u < n; ++u)
                for (ResourceId r : job_.resources(t)) {
                    auto ru = job_.resources(u);
                    if (std::find(ru.begin(), ru.end(), r) != ru.end())
                        no_overlap(t, u, x_[t] && x_[u],
                                   std::string(job_.resource_name(r)) +
                                       " is held by one task at a time");
                }
    }

    void encode_durations() {
        for (TaskId t = 0; t < job_.top_level_count(); ++t)
            add(start_[t] >= 0, "time starts at 0");
    }

    const Job& job_;
    const Scenario& s_;
    z3::context& c_;
    Clock::time_point deadline_;
    bool out_of_time_ = false;
    std::vector<z3::expr> x_, start_;
    std::vector<std::int64_t> duration_; // thousandths: up to 1e12, beyond 32 bits
    std::map<TaskId, std::vector<std::pair<ActorId, z3::expr>>> on_;
    std::vector<std::pair<z3::expr, std::string>> assertions_;
    std::vector<std::vector<bool>> required_;
};

// Z3's model may put work in the plan that nothing needs: a second alternative of
// a choice beside the one that is used, or a task no route from the final task
// reaches. `replay` refuses such a schedule (rules alternatives and unneeded), and
// a cell would never do it. So every task the plan can do without goes, dependents
// first (reverse topological order), until none can: the plan that is left is
// minimal (no task, and so no alternative's tasks, can go), its times are Z3's,
// and its makespan is at most Z3's (docs/semantics.md, "The Z3 encoding").
void drop_unused(const Job& job, ScheduleResult& r) {
    const std::size_t n = job.top_level_count();
    std::vector<char> kept(n, 0);
    std::vector<double> start(n, 0), end(n, 0);
    for (const ScheduledTask& t : r.schedule) {
        kept[t.task] = 1;
        start[t.task] = t.start;
        end[t.task] = t.end;
    }
    auto holds = [&](TaskId v) {
        return evaluate(job.precedence(v), [&](TaskId u) { return kept[u] && end[u] <= start[v]; });
    };
    // One pass suffices: dropping t can only make its own dependencies droppable,
    // and they come later in this order; dropping a task never lets an earlier
    // one go (precedence formulas are monotone).
    auto topo = job.topological_order();
    for (auto it = topo.rbegin(); it != topo.rend(); ++it) {
        const TaskId t = *it;
        if (!kept[t] || t == job.final_task())
            continue;
        kept[t] = 0; // only the tasks that name t can lose their precedence
        for (TaskId v : job.dependents(t))
            if (kept[v] && !holds(v)) {
                kept[t] = 1;
                break;
            }
    }
    std::erase_if(r.schedule, [&](const ScheduledTask& t) { return !kept[t.task]; });
    r.makespan = 0;
    for (const ScheduledTask& t : r.schedule)
        r.makespan = std::max(r.makespan, t.end);
}

template <class Model> ScheduleResult witness(const Job& job, const Encoding& enc, const Model& m) {
    ScheduleResult r;
    r.feasible = true;
    for (TaskId t = 0; t < job.top_level_count(); ++t) {
        if (!m.eval(enc.in_plan(t), true).is_true())
            continue;
        ScheduledTask st;
        st.task = t;
        st.start = static_cast<double>(m.eval(enc.start(t), true).get_numeral_int64()) / scale;
        st.end = static_cast<double>(m.eval(enc.end(t), true).get_numeral_int64()) / scale;
        for (const auto& [a, v] : enc.candidates(t))
            if (m.eval(v, true).is_true())
                st.actor = a;
        r.makespan = std::max(r.makespan, st.end);
        r.schedule.push_back(st);
    }
    std::stable_sort(
        r.schedule.begin(), r.schedule.end(),
        [](const ScheduledTask& a, const ScheduledTask& b) { return a.start < b.start; });
    drop_unused(job, r);
    return r;
}

} // namespace

namespace {

ScheduleResult z3_schedule_until(const Job& job, const Scenario& scenario,
                                 const ScheduleOptions& options, Clock::time_point deadline) {
    z3::context c;
    // Z3 checks its `timeout` only at some points (seconds late on 1,000 tasks): a
    // watchdog interrupts the context at the deadline too
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::thread watchdog;
    if (deadline != Clock::time_point::max())
        watchdog = std::thread([&] {
            std::unique_lock lock(m);
            if (!cv.wait_until(lock, deadline, [&] { return done; }))
                c.interrupt();
        });
    struct Joined {
        std::mutex& m;
        std::condition_variable& cv;
        bool& done;
        std::thread& t;
        ~Joined() {
            {
                std::lock_guard lock(m);
                done = true;
            }
            cv.notify_all();
            if (t.joinable())
                t.join();
        }
    } joined{m, cv, done, watchdog};
    Encoding enc(job, scenario, c, deadline);
    if (enc.out_of_time()) {
        ScheduleResult r;
        r.timed_out = true;
        return r;
    }
    z3::params p(c);
    // Z3's own limit: what is left (at least 1 ms; 0 would mean none)
    auto time_left = [&] {
        auto ms =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
        return static_cast<unsigned>(std::clamp<long long>(ms, 1, 86400000));
    };
    const bool bounded = deadline != Clock::time_point::max();
    if (bounded)
        p.set("timeout", time_left());
    // adding a quarter of a million assertions takes a second too: every 4096th
    // looks at the clock
    auto add_all = [&](auto&& add) {
        const auto& all = enc.assertions();
        for (std::size_t i = 0; i < all.size(); ++i) {
            if (bounded && i % 4096 == 0 && Clock::now() >= deadline)
                return false;
            add(i, all[i].first, all[i].second);
        }
        return true;
    };
    if (!options.optimal) {
        // First without tracking literals (they cost on large jobs: tests/bench/z3_bench);
        // only an unsat answer is asked again, tracked, for its core.
        z3::solver plain(c);
        plain.set(p);
        ScheduleResult r;
        if (!add_all([&](std::size_t, const z3::expr& e, const std::string&) { plain.add(e); })) {
            r.timed_out = true;
            return r;
        }
        auto first = plain.check();
        if (first == z3::sat)
            r = witness(job, enc, plain.get_model());
        else if (first == z3::unknown)
            r.timed_out = true;
        if (options.smt2)
            r.smt2 = plain.to_smt2();
        if (first != z3::unsat)
            return r;
        z3::solver s(c);
        if (options.minimize_core)
            p.set("core.minimize", true);
        if (bounded) {
            if (Clock::now() >= deadline) {
                r.timed_out = true;
                return r;
            }
            p.set("timeout", time_left());
        }
        s.set(p);
        std::map<std::string, std::string> reason; // tracking literal -> rule
        if (!add_all([&](std::size_t i, const z3::expr& e, const std::string& name) {
                std::string label = "a" + std::to_string(i);
                reason[label] = name;
                s.add(e, label.c_str());
            })) {
            r.timed_out = true;
            return r;
        }
        switch (s.check()) {
        case z3::sat: // cannot be: the same assertions were unsat
            break;
        case z3::unsat:
            // the rules in the core; the inadmissible tasks first, they are the cause
            for (const auto& lit : s.unsat_core()) {
                const std::string& why = reason[lit.to_string()];
                if (std::find(r.why.begin(), r.why.end(), why) == r.why.end())
                    r.why.push_back(why);
            }
            std::sort(r.why.begin(), r.why.end()); // Z3's order is not stable across versions
            std::stable_partition(r.why.begin(), r.why.end(), [](const std::string& w) {
                return w.find(" needs ") != std::string::npos;
            });
            break;
        case z3::unknown:
            r.timed_out = true;
            break;
        }
        return r;
    }
    z3::optimize o(c);
    o.set(p);
    z3::expr makespan = c.int_const("makespan");
    if (!add_all([&](std::size_t, const z3::expr& e, const std::string&) { o.add(e); })) {
        ScheduleResult r;
        r.timed_out = true;
        return r;
    }
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        o.add(z3::implies(enc.in_plan(t), enc.end(t) <= makespan));
    o.add(makespan >= 0);
    if (options.upper_bound)
        o.add(makespan <=
              c.int_val(static_cast<int64_t>(std::llround(*options.upper_bound * scale))));
    o.minimize(makespan);
    ScheduleResult r;
    auto verdict = o.check();
    if (verdict == z3::sat) {
        r = witness(job, enc, o.get_model());
        r.proven_optimal = true;
    } else if (verdict == z3::unknown) {
        r.timed_out = true;
    } else {
        // no schedule: the reasons come from the tracked, unoptimised query's core
        // (z3::optimize gives none); an upper bound alone cannot be the cause, as the
        // caller's bound is a makespan some schedule has, but say so if it ever is
        ScheduleOptions plain = options;
        plain.optimal = false;
        plain.smt2 = false;
        ScheduleResult why = z3_schedule_until(job, scenario, plain, deadline);
        if (why.feasible && options.upper_bound)
            r.why = {"no schedule ends by " + std::to_string(*options.upper_bound)};
        else
            r.why = std::move(why.why);
        r.timed_out = why.timed_out;
    }
    if (options.smt2) {
        std::ostringstream text;
        text << o << "(check-sat)\n";
        r.smt2 = text.str();
    }
    return r;
}

} // namespace

ScheduleResult z3_schedule(const Job& job, const Scenario& scenario,
                           const ScheduleOptions& options) {
    // the time limit bounds the whole call: the encoding, and every query asked
    // with what is left of it
    const Clock::time_point deadline =
        options.timeout_ms ? Clock::now() + std::chrono::milliseconds(options.timeout_ms)
                           : Clock::time_point::max();
    return z3_schedule_until(job, scenario, options, deadline);
}

} // namespace hrcplan::verify
