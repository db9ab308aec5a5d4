// hrcplan/codec.hpp: a state as bytes and back, exactly
// (docs/verification.md#the-packed-frontier).
//
// Layout, bit by bit (little end first): the graph's and the scenario's numbers in
// the tables; per node its status (2 bits), needed == 1 (1), anything else (1: then
// needed, restores, corrections, failures and abandons, a byte each, and the actor
// when it is not the running one's); a running node's actor; per actor the node
// it runs, per resource its holder; per choice undecided (1) or its alternative,
// how and by what it was decided; the failure counts, the failure bound and the
// step; the achievable set (a bit a node) and the ready list. Numbers are `small`:
// 4 bits below 15, else 4 + 32.
#include <hrcplan/codec.hpp>

#include "transition.hpp"

#include <atomic>
#include <mutex>
#include <unordered_map>

namespace hrcplan {

namespace {

struct Writer {
    std::vector<std::uint8_t>& out;
    std::uint64_t acc = 0;
    unsigned n = 0;
    void put(std::uint64_t v, unsigned width) { // width <= 32
        acc |= (v & ((std::uint64_t{1} << width) - 1)) << n;
        n += width;
        while (n >= 8) {
            out.push_back(static_cast<std::uint8_t>(acc));
            acc >>= 8;
            n -= 8;
        }
    }
    void small(std::uint64_t v) {
        if (v < 15) {
            put(v, 4);
        } else if (v <= 0xFFFFFFFFu) {
            put(15, 4);
            put(v, 32);
        } else { // a step past 2^32: two words
            put(15, 4);
            put(0xFFFFFFFFu, 32);
            put(v & 0xFFFFFFFFu, 32);
            put(v >> 32, 32);
        }
    }
    // a node or actor number that may be "none" (all ones): shifted by one
    void id(std::uint32_t v) { small(v == 0xFFFFFFFFu ? 0 : std::uint64_t{v} + 1); }
    void flush() {
        if (n > 0)
            out.push_back(static_cast<std::uint8_t>(acc));
        acc = 0;
        n = 0;
    }
};

struct Reader {
    const std::uint8_t* in;
    std::uint64_t acc = 0;
    unsigned n = 0;
    std::uint64_t get(unsigned width) {
        while (n < width) {
            acc |= std::uint64_t{*in++} << n;
            n += 8;
        }
        const std::uint64_t v = acc & ((std::uint64_t{1} << width) - 1);
        acc >>= width;
        n -= width;
        return v;
    }
    std::uint64_t small() {
        const std::uint64_t v = get(4);
        if (v < 15)
            return v;
        const std::uint64_t w = get(32);
        if (w != 0xFFFFFFFFu)
            return w;
        const std::uint64_t lo = get(32);
        return lo | (get(32) << 32);
    }
    std::uint32_t id() {
        const std::uint64_t v = small();
        return v == 0 ? 0xFFFFFFFFu : static_cast<std::uint32_t>(v - 1);
    }
};

// A table of shared values by their address: the number of each, and each kept
// alive while the table lives.
template <class T> struct Table {
    std::vector<std::shared_ptr<const T>> values;
    std::unordered_map<const T*, std::uint32_t> index;
    std::uint32_t intern(const std::shared_ptr<const T>& v) {
        auto [it, fresh] = index.emplace(v.get(), static_cast<std::uint32_t>(values.size()));
        if (fresh)
            values.push_back(v);
        return it->second;
    }
};

} // namespace

struct StateCodec::Tables {
    mutable std::mutex mutex; // pack() interns; unpack() reads what is there
    Table<detail::Graph> graphs;
    Table<Scenario> scenarios;
    std::optional<State> prototype; // the job and what every state has alike
    // the tables' identity, new for each codec and at each clear(): what the
    // threads' caches compare (an address can be a new codec's, an old graph's
    // address a new graph's)
    std::atomic<std::uint64_t> identity{next_identity()};
    static std::uint64_t next_identity() {
        static std::atomic<std::uint64_t> counter{1};
        return counter.fetch_add(1);
    }
};

namespace {

// per thread, the last graph and scenario interned by a codec: most states of a
// level share them, and then pack() takes no lock
struct Cache {
    std::uint64_t identity = 0;
    const void* graph = nullptr;
    std::uint32_t graph_id = 0;
    const void* scenario = nullptr;
    std::uint32_t scenario_id = 0;
};
thread_local Cache cache;

} // namespace

StateCodec::StateCodec() : t_(std::make_unique<Tables>()) {}
StateCodec::~StateCodec() = default;

std::size_t StateCodec::graphs() const {
    std::lock_guard lock(t_->mutex);
    return t_->graphs.values.size();
}

std::size_t StateCodec::scenarios() const {
    std::lock_guard lock(t_->mutex);
    return t_->scenarios.values.size();
}

void StateCodec::clear() {
    std::lock_guard lock(t_->mutex);
    t_->graphs = {};
    t_->scenarios = {};
    t_->identity = Tables::next_identity();
}

std::size_t StateCodec::pack(const State& s, std::vector<std::uint8_t>& out) {
    const std::size_t before = out.size();
    std::uint32_t graph_id = 0, scenario_id = 0;
    {
        Cache& c = cache;
        const bool same_tables = c.identity == t_->identity.load(std::memory_order_relaxed);
        if (same_tables && c.graph == s.graph_.get() && c.scenario == s.scenario_.get()) {
            graph_id = c.graph_id;
            scenario_id = c.scenario_id;
        } else {
            std::lock_guard lock(t_->mutex);
            if (!t_->prototype)
                t_->prototype.emplace(s);
            graph_id = t_->graphs.intern(s.graph_);
            scenario_id = t_->scenarios.intern(s.scenario_);
            c = Cache{t_->identity.load(), s.graph_.get(), graph_id, s.scenario_.get(),
                      scenario_id};
        }
    }
    Writer w{out};
    w.small(graph_id);
    w.small(scenario_id);
    const std::size_t n = s.node_count();
    for (NodeId x = 0; x < n; ++x) {
        const TaskRun& r = s.tasks_[x];
        const bool running = r.status == Status::running;
        const bool plain = r.needed <= 1 && r.restores == 0 && r.corrections == 0 &&
                           r.failures == 0 && r.abandons == 0 && (running || r.actor == no_actor);
        w.put(static_cast<std::uint32_t>(r.status), 2);
        w.put(r.needed == 1 ? 1 : 0, 1);
        w.put(plain ? 0 : 1, 1);
        if (!plain) {
            w.put(r.needed, 8);
            w.put(r.restores, 8);
            w.put(r.corrections, 8);
            w.put(r.failures, 8);
            w.put(r.abandons, 8);
            if (!running)
                w.id(r.actor);
        }
        if (running)
            w.id(r.actor);
    }
    w.small(s.actor_task_.size());
    for (NodeId x : s.actor_task_)
        w.id(x);
    w.small(s.resource_holder_.size());
    for (std::size_t i = 0; i < s.resource_holder_.size(); ++i)
        w.id(s.resource_holder_[i]);
    w.small(s.decisions_.size());
    for (std::size_t i = 0; i < s.decisions_.size(); ++i) {
        const Decision& d = s.decisions_[i];
        const bool undecided = d == Decision{};
        w.put(undecided ? 1 : 0, 1);
        if (undecided)
            continue;
        w.small(static_cast<std::uint32_t>(d.alternative + 1));
        w.put(static_cast<std::uint32_t>(d.by), 3);
        w.id(d.cause);
    }
    w.small(static_cast<std::uint32_t>(s.failures_));
    w.small(static_cast<std::uint32_t>(s.loss_failures_));
    w.small(static_cast<std::uint32_t>(s.options_.max_failures));
    w.small(s.step_);
    const std::vector<bool>& ach = *s.achievable_;
    w.small(ach.size());
    for (bool a : ach)
        w.put(a ? 1 : 0, 1);
    const std::vector<NodeId>& ready = *s.ready_;
    w.small(ready.size());
    for (NodeId x : ready)
        w.small(x);
    w.flush();
    return out.size() - before;
}

State StateCodec::unpack(const std::uint8_t* in) const {
    Reader r{in};
    const auto graph_id = static_cast<std::uint32_t>(r.small());
    const auto scenario_id = static_cast<std::uint32_t>(r.small());
    State s = [&] {
        std::lock_guard lock(t_->mutex);
        State p = *t_->prototype;
        p.graph_ = t_->graphs.values.at(graph_id);
        p.scenario_ = t_->scenarios.values.at(scenario_id);
        return p;
    }();
    const std::size_t n = s.graph_->nodes.size();
    std::vector<TaskRun> tasks(n);
    for (NodeId x = 0; x < n; ++x) {
        TaskRun& t = tasks[x];
        t.status = static_cast<Status>(r.get(2));
        t.needed = static_cast<std::uint8_t>(r.get(1));
        const bool plain = r.get(1) == 0;
        const bool running = t.status == Status::running;
        if (!plain) {
            t.needed = static_cast<std::uint8_t>(r.get(8));
            t.restores = static_cast<std::uint8_t>(r.get(8));
            t.corrections = static_cast<std::uint8_t>(r.get(8));
            t.failures = static_cast<std::uint8_t>(r.get(8));
            t.abandons = static_cast<std::uint8_t>(r.get(8));
            if (!running)
                t.actor = r.id();
        }
        if (running)
            t.actor = r.id();
    }
    s.tasks_ = PersistentVector<TaskRun>(tasks);
    s.actor_task_.resize(static_cast<std::size_t>(r.small()));
    for (NodeId& x : s.actor_task_)
        x = r.id();
    std::vector<NodeId> holders(static_cast<std::size_t>(r.small()));
    for (NodeId& x : holders)
        x = r.id();
    s.resource_holder_ = PersistentVector<NodeId>(holders);
    std::vector<Decision> decisions(static_cast<std::size_t>(r.small()));
    for (Decision& d : decisions) {
        if (r.get(1) == 1)
            continue;
        d.alternative = static_cast<std::int32_t>(r.small()) - 1;
        d.by = static_cast<DecidedBy>(r.get(3));
        d.cause = r.id();
    }
    s.decisions_ = PersistentVector<Decision>(decisions);
    s.failures_ = static_cast<int>(r.small());
    s.loss_failures_ = static_cast<int>(r.small());
    s.options_.max_failures = static_cast<int>(r.small());
    s.step_ = r.small();
    std::vector<bool> ach(static_cast<std::size_t>(r.small()));
    for (std::size_t i = 0; i < ach.size(); ++i)
        ach[i] = r.get(1) == 1;
    s.achievable_ = std::make_shared<const std::vector<bool>>(std::move(ach));
    std::vector<NodeId> ready(static_cast<std::size_t>(r.small()));
    for (NodeId& x : ready)
        x = static_cast<NodeId>(r.small());
    s.ready_ = std::make_shared<const std::vector<NodeId>>(std::move(ready));
    return s;
}

} // namespace hrcplan
