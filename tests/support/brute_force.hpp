// The minimum makespan by exhaustive search, for the differential tests of the Z3
// encoding: every plan (a set with the final task, each task admissible and its
// precedence true on the set), every activity list of it that respects
// precedence (each task after a set of placed tasks on which its formula holds),
// every choice of actors; each list scheduled by the serial schedule generation
// scheme (each task at the earliest time its precedence, actor and resources
// allow). For a regular objective such as the makespan these schedules include an
// optimal one. Exponential: for small jobs and for the chain-like models.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

namespace hrcplan::testing {

inline double brute_force_makespan(const Job& job, const Scenario& s) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    const std::size_t n = job.top_level_count();
    double best = inf;
    struct Interval {
        double from, to;
        ActorId actor;
        TaskId task;
    };
    std::vector<std::vector<ActorId>> candidates(n);
    for (TaskId t = 0; t < n; ++t)
        for (ActorId a = 0; a < job.actor_count(); ++a)
            if (can_take(job, t, a, s))
                candidates[t].push_back(a);
    for (std::uint64_t plan = 0; plan < (std::uint64_t{1} << n); ++plan) {
        auto in = [&](TaskId u) { return bool(plan >> u & 1u); };
        if (!in(job.final_task()))
            continue;
        std::vector<TaskId> tasks;
        bool ok = true;
        for (TaskId t = 0; t < n && ok; ++t)
            if (in(t)) {
                tasks.push_back(t);
                ok = !candidates[t].empty() && evaluate(job.precedence(t), in);
            }
        if (!ok)
            continue;
        std::vector<double> end(n, inf);
        std::vector<Interval> busy;
        std::vector<bool> placed(n, false);
        // the earliest time t's precedence holds on what ended: max over &, min over |
        std::function<double(FormulaView)> ready = [&](FormulaView f) -> double {
            switch (f.kind()) {
            case FormulaView::Kind::truth:
                return 0;
            case FormulaView::Kind::ref:
                return end[f.task()];
            case FormulaView::Kind::all: {
                double m = 0;
                for (FormulaView op : f)
                    m = std::max(m, ready(op));
                return m;
            }
            case FormulaView::Kind::any: {
                double m = inf;
                for (FormulaView op : f)
                    m = std::min(m, ready(op));
                return m;
            }
            }
            return 0;
        };
        std::function<void(std::size_t, double)> place = [&](std::size_t count, double makespan) {
            if (makespan >= best)
                return; // cannot improve
            if (count == tasks.size()) {
                best = makespan;
                return;
            }
            for (TaskId t : tasks) {
                if (placed[t])
                    continue;
                double at = ready(job.precedence(t));
                if (at == inf)
                    continue;
                double d = job.duration(t);
                for (ActorId a : candidates[t]) {
                    auto clashes = [&](double from) {
                        for (const auto& iv : busy) {
                            if (!(from < iv.to && iv.from < from + d))
                                continue;
                            if (iv.actor == a)
                                return true;
                            for (ResourceId r : job.resources(t)) {
                                auto ru = job.resources(iv.task);
                                if (std::find(ru.begin(), ru.end(), r) != ru.end())
                                    return true;
                            }
                        }
                        return false;
                    };
                    std::vector<double> starts{at};
                    for (const auto& iv : busy)
                        if (iv.to > at)
                            starts.push_back(iv.to);
                    std::sort(starts.begin(), starts.end());
                    double chosen = at;
                    for (double from : starts)
                        if (!clashes(from)) {
                            chosen = from;
                            break;
                        }
                    placed[t] = true;
                    end[t] = chosen + d;
                    busy.push_back({chosen, chosen + d, a, t});
                    place(count + 1, std::max(makespan, chosen + d));
                    busy.pop_back();
                    end[t] = inf;
                    placed[t] = false;
                }
            }
        };
        place(0, 0);
    }
    return best;
}

} // namespace hrcplan::testing
