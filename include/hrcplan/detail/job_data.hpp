// The representation behind a Job handle. Not part of the stable API: use the
// accessors of hrcplan::Job. It is public only so that those accessors can be
// defined where the compiler can inline them in the scheduler's hot loops.
#pragma once

#include <hrcplan/job.hpp>

namespace hrcplan::detail {

/// One task, 64 bytes; its strings live in JobData::strings.
struct TaskRecord {
    std::uint32_t id_off = 0, id_len = 0;
    std::uint32_t desc_off = 0, desc_len = 0;
    std::uint32_t formula = 0; ///< index of the root node in JobData::formulas
    std::uint32_t res_off = 0; ///< into JobData::resource_refs
    std::uint16_t res_count = 0;
    std::uint16_t level = 1;
    std::uint16_t retries = 0;
    Who who;
    BlockId restore = no_block;
    BlockId correct = no_block;
    BlockId block = no_block; ///< the block this template task belongs to
    double duration = 1.0;
};

/// Comments kept from the text for the printer; not part of a job's meaning.
struct Comments {
    std::uint32_t index = 0; ///< actor or top-level task
    std::vector<std::string> leading;
    std::string trailing;
};

struct JobData {
    std::string name;
    SourcePos pos;
    std::vector<Actor> actors;
    std::string strings;
    std::vector<TaskRecord> tasks;
    std::vector<SourcePos> task_pos;
    std::vector<FormulaNode> formulas;
    std::vector<ResourceId> resource_refs;
    std::vector<std::string> resources;
    std::vector<Block> blocks;
    std::vector<TaskId> by_id;                 ///< top-level tasks sorted by id
    std::vector<TaskId> topo;                  ///< top-level tasks, dependencies first
    std::vector<std::uint32_t> dependents_off; ///< CSR over top-level tasks
    std::vector<TaskId> dependents;
    Comments header_comments;
    std::vector<std::string> end_comments;
    std::vector<Comments> actor_comments; ///< sparse, by index
    std::vector<Comments> task_comments;  ///< sparse, by index
    std::uint32_t top_level = 0;
    TaskId final = no_task;

    [[nodiscard]] std::string_view str(std::uint32_t off, std::uint32_t len) const {
        return std::string_view(strings).substr(off, len);
    }
};

} // namespace hrcplan::detail
