#include <hrcplan/detail/job_data.hpp>
#include <hrcplan/job.hpp>

#include <algorithm>

namespace hrcplan {

std::string_view to_string(ActorKind k) noexcept {
    return k == ActorKind::human ? "human" : "robot";
}
std::string_view to_string(BlockKind k) noexcept {
    return k == BlockKind::restore ? "restore" : "correct";
}

namespace {
const std::shared_ptr<const detail::JobData>& empty_job_data() {
    static const auto empty = std::make_shared<const detail::JobData>();
    return empty;
}
} // namespace

Job::Job() : data_(empty_job_data()) {}

const detail::JobData& detail::data_of(const Job& job) noexcept {
    return *job.data_;
}
Job detail::make_job(std::shared_ptr<const JobData> data) {
    return Job(std::move(data));
}

std::string_view Job::name() const noexcept {
    return data_->name;
}
SourcePos Job::pos() const noexcept {
    return data_->pos;
}
std::size_t Job::actor_count() const noexcept {
    return data_->actors.size();
}
const Actor& Job::actor(ActorId a) const {
    return data_->actors.at(a);
}

std::optional<ActorId> Job::find_actor(std::string_view name) const {
    for (std::size_t i = 0; i < data_->actors.size(); ++i)
        if (data_->actors[i].name == name)
            return static_cast<ActorId>(i);
    return std::nullopt;
}

std::vector<ActorId> Job::humans() const {
    std::vector<ActorId> out;
    for (std::size_t i = 0; i < data_->actors.size(); ++i)
        if (data_->actors[i].kind == ActorKind::human)
            out.push_back(static_cast<ActorId>(i));
    return out;
}

std::vector<ActorId> Job::robots() const {
    std::vector<ActorId> out;
    for (std::size_t i = 0; i < data_->actors.size(); ++i)
        if (data_->actors[i].kind == ActorKind::robot)
            out.push_back(static_cast<ActorId>(i));
    return out;
}

std::size_t Job::task_count() const noexcept {
    return data_->tasks.size();
}
std::size_t Job::top_level_count() const noexcept {
    return data_->top_level;
}

std::optional<TaskId> Job::find(std::string_view id) const {
    const auto& d = *data_;
    auto it =
        std::lower_bound(d.by_id.begin(), d.by_id.end(), id, [&](TaskId t, std::string_view key) {
            return d.str(d.tasks[t].id_off, d.tasks[t].id_len) < key;
        });
    if (it != d.by_id.end() && d.str(d.tasks[*it].id_off, d.tasks[*it].id_len) == id)
        return *it;
    return std::nullopt;
}

std::string_view Job::id(TaskId t) const {
    const auto& r = data_->tasks.at(t);
    return data_->str(r.id_off, r.id_len);
}

std::string Job::qualified_id(TaskId t) const {
    BlockId b = block_of(t);
    if (b == no_block)
        return std::string(id(t));
    const Block& blk = block(b);
    return qualified_id(blk.owner) + "." + std::string(to_string(blk.kind)) + "." +
           std::string(id(t));
}

std::string_view Job::description(TaskId t) const {
    const auto& r = data_->tasks.at(t);
    return data_->str(r.desc_off, r.desc_len);
}

Who Job::who(TaskId t) const {
    return data_->tasks.at(t).who;
}

std::string Job::who_text(TaskId t) const {
    Who w = who(t);
    switch (w.kind) {
    case Who::Kind::any_human:
        return "any human";
    case Who::Kind::any_robot:
        return "any robot";
    case Who::Kind::actor:
        break;
    }
    return data_->actors.at(w.actor).name;
}

bool Job::is_human_task(TaskId t) const {
    Who w = who(t);
    if (w.kind == Who::Kind::actor)
        return data_->actors.at(w.actor).kind == ActorKind::human;
    return w.kind == Who::Kind::any_human;
}

int Job::level(TaskId t) const {
    return data_->tasks.at(t).level;
}
double Job::duration(TaskId t) const {
    return data_->tasks.at(t).duration;
}
int Job::retries(TaskId t) const {
    return data_->tasks.at(t).retries;
}

std::span<const ResourceId> Job::resources(TaskId t) const {
    const auto& r = data_->tasks.at(t);
    return std::span<const ResourceId>(data_->resource_refs).subspan(r.res_off, r.res_count);
}

FormulaView Job::precedence(TaskId t) const {
    return FormulaView(&data_->formulas.at(data_->tasks.at(t).formula));
}
TaskId Job::final_task() const noexcept {
    return data_->final;
}
SourcePos Job::pos(TaskId t) const {
    return data_->task_pos.at(t);
}
BlockId Job::restore_block(TaskId t) const {
    return data_->tasks.at(t).restore;
}
BlockId Job::correct_block(TaskId t) const {
    return data_->tasks.at(t).correct;
}
BlockId Job::block_of(TaskId t) const {
    return data_->tasks.at(t).block;
}
std::size_t Job::block_count() const noexcept {
    return data_->blocks.size();
}
const Block& Job::block(BlockId b) const {
    return data_->blocks.at(b);
}
std::vector<TaskId> Job::block_exits(BlockId b) const {
    const Block& blk = block(b);
    std::vector<char> named(blk.count, 0);
    for (TaskId x = blk.first; x < blk.first + blk.count; ++x)
        for_each_ref(precedence(x), [&](TaskId u) {
            if (u >= blk.first && u < blk.first + blk.count)
                named[u - blk.first] = 1;
        });
    std::vector<TaskId> exits;
    for (std::uint32_t i = 0; i < blk.count; ++i)
        if (!named[i])
            exits.push_back(blk.first + i);
    return exits;
}
std::size_t Job::resource_count() const noexcept {
    return data_->resources.size();
}
std::string_view Job::resource_name(ResourceId r) const {
    return data_->resources.at(r);
}
std::span<const TaskId> Job::topological_order() const noexcept {
    return data_->topo;
}

std::span<const TaskId> Job::dependents(TaskId t) const {
    const auto& d = *data_;
    if (t >= d.top_level)
        return {};
    return std::span<const TaskId>(d.dependents)
        .subspan(d.dependents_off[t], d.dependents_off[t + 1] - d.dependents_off[t]);
}

std::size_t Job::memory_bytes() const noexcept {
    const auto& d = *data_;
    std::size_t bytes = sizeof(d) + d.name.capacity() + d.strings.capacity();
    bytes += d.actors.capacity() * sizeof(Actor);
    for (const auto& a : d.actors)
        bytes += a.name.capacity() > 15 ? a.name.capacity() : 0;
    bytes += d.tasks.capacity() * sizeof(detail::TaskRecord);
    bytes += d.task_pos.capacity() * sizeof(SourcePos);
    bytes += d.formulas.capacity() * sizeof(FormulaNode);
    bytes += d.resource_refs.capacity() * sizeof(ResourceId);
    bytes += d.resources.capacity() * sizeof(std::string);
    for (const auto& r : d.resources)
        bytes += r.capacity() > 15 ? r.capacity() : 0;
    bytes += d.blocks.capacity() * sizeof(Block);
    bytes += (d.by_id.capacity() + d.topo.capacity() + d.dependents.capacity()) * sizeof(TaskId);
    bytes += d.dependents_off.capacity() * sizeof(std::uint32_t);
    return bytes;
}

bool operator==(const Job& a, const Job& b) {
    if (a.data_ == b.data_)
        return true;
    const auto& x = *a.data_;
    const auto& y = *b.data_;
    if (x.name != y.name || x.actors != y.actors || x.tasks.size() != y.tasks.size() ||
        x.top_level != y.top_level || x.final != y.final || x.blocks != y.blocks)
        return false;
    for (TaskId t = 0; t < x.tasks.size(); ++t) {
        const auto& p = x.tasks[t];
        const auto& q = y.tasks[t];
        if (a.id(t) != b.id(t) || a.description(t) != b.description(t) || !(p.who == q.who) ||
            p.level != q.level || p.retries != q.retries || p.duration != q.duration ||
            p.restore != q.restore || p.correct != q.correct || p.block != q.block)
            return false;
        auto fa = a.precedence(t);
        auto fb = b.precedence(t);
        if (fa.size() != fb.size() || !std::equal(fa.data(), fa.data() + fa.size(), fb.data()))
            return false;
        auto ra = a.resources(t);
        auto rb = b.resources(t);
        if (ra.size() != rb.size())
            return false;
        for (std::size_t i = 0; i < ra.size(); ++i)
            if (a.resource_name(ra[i]) != b.resource_name(rb[i]))
                return false;
    }
    return true;
}

// ---------------------------------------------------------------- formula specs

FormulaSpec FormulaSpec::ref(std::string id, SourcePos pos) {
    FormulaSpec f;
    f.kind = Kind::ref;
    f.id = std::move(id);
    f.pos = pos;
    return f;
}

FormulaSpec FormulaSpec::truth(SourcePos pos) {
    FormulaSpec f;
    f.pos = pos;
    return f;
}

namespace {
FormulaSpec combine(FormulaSpec::Kind kind, std::vector<FormulaSpec> ops, SourcePos pos) {
    FormulaSpec f;
    f.kind = kind;
    f.pos = pos;
    for (auto& op : ops) {
        if (op.kind == kind) {
            for (auto& inner : op.operands)
                f.operands.push_back(std::move(inner));
        } else {
            f.operands.push_back(std::move(op));
        }
    }
    if (f.operands.size() == 1) {
        FormulaSpec only = std::move(f.operands.front());
        return only;
    }
    return f;
}
} // namespace

FormulaSpec FormulaSpec::all(std::vector<FormulaSpec> ops, SourcePos pos) {
    return combine(Kind::all, std::move(ops), pos);
}

FormulaSpec FormulaSpec::any(std::vector<FormulaSpec> ops, SourcePos pos) {
    return combine(Kind::any, std::move(ops), pos);
}

FormulaSpec operator&(FormulaSpec a, FormulaSpec b) {
    SourcePos p = a.pos;
    std::vector<FormulaSpec> ops;
    ops.push_back(std::move(a));
    ops.push_back(std::move(b));
    return FormulaSpec::all(std::move(ops), p);
}

FormulaSpec operator|(FormulaSpec a, FormulaSpec b) {
    SourcePos p = a.pos;
    std::vector<FormulaSpec> ops;
    ops.push_back(std::move(a));
    ops.push_back(std::move(b));
    return FormulaSpec::any(std::move(ops), p);
}

} // namespace hrcplan
