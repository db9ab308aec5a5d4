// The job's AND/OR graph as DOT (pictures.hpp).
#include <hrcplan/print.hpp>
#include <hrcplan/verify/pictures.hpp>

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

namespace hrcplan::verify {

DotOptions::Direction dot_direction(const Job& job) {
    // ranks of the top-level tasks by the longest precedence chain (Kahn's order,
    // iterative; tasks on a cycle, which check reports, keep rank 0)
    const std::size_t n = job.top_level_count();
    std::vector<std::vector<TaskId>> next(n);
    std::vector<std::size_t> pending(n, 0), rank(n, 0);
    for (TaskId t = 0; t < n; ++t)
        for_each_ref(job.precedence(t), [&](TaskId r) {
            if (r < n) {
                next[r].push_back(t);
                ++pending[t];
            }
        });
    std::vector<TaskId> ready;
    for (TaskId t = 0; t < n; ++t)
        if (pending[t] == 0)
            ready.push_back(t);
    while (!ready.empty()) {
        TaskId t = ready.back();
        ready.pop_back();
        for (TaskId s : next[t]) {
            rank[s] = std::max(rank[s], rank[t] + 1);
            if (--pending[s] == 0)
                ready.push_back(s);
        }
    }
    std::map<std::size_t, std::size_t> width;
    std::size_t depth = 0, breadth = 0;
    for (TaskId t = 0; t < n; ++t) {
        depth = std::max(depth, rank[t] + 1);
        breadth = std::max(breadth, ++width[rank[t]]);
    }
    return depth <= 8 || depth <= breadth ? DotOptions::Direction::left_right
                                          : DotOptions::Direction::top_bottom;
}

namespace {
// `&` as `&amp;`: Graphviz decodes character references in labels and tooltips
std::string amp(std::string_view text) {
    std::string e;
    for (char c : text)
        e += c == '&' ? std::string("&amp;") : std::string(1, c);
    return e;
}
} // namespace

std::string export_dot(const Job& job, const DotOptions& options) {
    std::ostringstream o;
    auto q = [](std::string_view s) { return quote(s); };
    const bool traced = !options.marks.empty();
    auto direction = options.direction == DotOptions::Direction::automatic ? dot_direction(job)
                                                                           : options.direction;
    o << "digraph " << q(job.name())
      << " {\n  rankdir=" << (direction == DotOptions::Direction::top_bottom ? "TB" : "LR")
      << ";\n  node [fontname=\"Helvetica\", fontsize=11];\n"
      << "  edge [color=\"#555555\", fontname=\"Helvetica\", fontsize=10];\n  label="
      << q(amp(std::string(job.name()) + (traced ? " (coloured by the run)" : "")))
      << "; labelloc=t; fontname=\"Helvetica\";\n";
    int gate = 0;
    std::function<std::string(FormulaView, const std::string&)> node =
        [&](FormulaView f, const std::string& owner) {
            switch (f.kind()) {
            case FormulaView::Kind::truth:
                return std::string();
            case FormulaView::Kind::ref:
                return q(job.qualified_id(f.task()));
            case FormulaView::Kind::all:
            case FormulaView::Kind::any: {
                bool any = f.kind() == FormulaView::Kind::any;
                std::string id =
                    "\"" + std::string(any ? "or" : "and") + std::to_string(gate++) + "\"";
                o << "  " << id << " [label=\"" << (any ? "|" : "&")
                  << "\", shape=" << (any ? "diamond" : "circle")
                  << (any ? ", style=filled, fillcolor=\"#ffe9a8\", tooltip=\"choice point of " +
                                owner + "\""
                          : ", tooltip=\"all of these before " + owner + "\"")
                  << ", width=0.3, height=0.3, fixedsize=true];\n";
                for (FormulaView op : f) {
                    std::string from = node(op, owner);
                    if (!from.empty())
                        o << "  " << from << " -> " << id << ";\n";
                }
                return id;
            }
            }
            return std::string();
        };
    auto actor_fill = [&](TaskId t) { return job.is_human_task(t) ? "#dbe9ff" : "#ffe3c2"; };
    auto task = [&](TaskId t) {
        const std::string id = job.qualified_id(t);
        // the id, the description (cut to 32 characters), the actor, level,
        // duration and resources: what a reviewer reads off the box
        auto esc = [](std::string_view text) {
            std::string e;
            for (char c : text) {
                if (c == '"' || c == '\\')
                    e += '\\';
                if (c == '&')
                    e += "&amp;"; // Graphviz decodes entities in labels: `&amp;` in a description
                                  // stays
                else
                    e += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
            }
            return e;
        };
        std::string label = id;
        std::string_view d = job.description(t);
        if (!d.empty()) {
            // the first 32 characters (UTF-8 code points, not bytes)
            std::size_t cut = 0, chars = 0;
            while (cut < d.size() && chars < 32) {
                ++cut;
                while (cut < d.size() && (static_cast<unsigned char>(d[cut]) & 0xC0) == 0x80)
                    ++cut; // the rest of this character's sequence
                ++chars;
            }
            std::string shown(d.substr(0, cut));
            label += "\\n" + esc(shown) + (d.size() > shown.size() ? "..." : "");
        }
        label += "\\n" + job.who_text(t);
        if (job.is_human_task(t) && job.level(t) > 1)
            label += ", level " + std::to_string(job.level(t));
        {
            std::ostringstream dur;
            dur << job.duration(t);
            label += ", duration " + dur.str();
            if (job.retries(t) > 0)
                label += ", retries " + std::to_string(job.retries(t));
        }
        if (!job.resources(t).empty()) {
            label += "\\nuses";
            for (std::size_t k = 0; k < job.resources(t).size(); ++k)
                label += (k ? ", " : " ") + esc(job.resource_name(job.resources(t)[k]));
        }
        std::string style = "rounded,filled", fill = actor_fill(t), color = "#333333",
                    font = "#000000";
        std::string tooltip = job.description(t).empty() ? id : std::string(job.description(t));
        int pen = 1;
        if (traced) {
            auto m = options.marks.find(id);
            TaskMark mark = m == options.marks.end() ? TaskMark{} : m->second;
            using O = TaskMark::Outcome;
            switch (mark.outcome) {
            case O::untouched:
                fill = "#ffffff";
                break;
            case O::running:
                fill = "#fff3b0";
                tooltip += " (running at the end)";
                break;
            case O::done:
                fill = "#b7e4c7";
                tooltip += " (done)";
                break;
            case O::failed:
                fill = "#f4a3a3";
                tooltip += " (failed)";
                break;
            case O::discarded:
                fill = "#e0e0e0";
                style += ",dashed";
                font = "#777777";
                tooltip += " (discarded)";
                break;
            case O::abandoned:
                fill = "#f5b041";
                style += ",dashed";
                tooltip += " (abandoned while it ran: its choice went another way)";
                break;
            }
            if (mark.failed_once && mark.outcome != O::failed) {
                color = "#c0392b";
                pen = 3;
                tooltip += ", after a failure";
            }
            if (mark.recovery) {
                color = mark.failed_once ? color : "#1f5fbf";
                pen = std::max(pen, 2);
                tooltip += ", brought in by a failure";
            }
        }
        if (t == job.final_task())
            style += ",bold", pen = std::max(pen, 2);
        o << "  " << q(id) << " [shape=box, style=\"" << style << "\", fillcolor=\"" << fill
          << "\", color=\"" << color << "\", fontcolor=\"" << font << "\", penwidth=" << pen
          << ", label=\"" << label << "\", tooltip=" << q(amp(tooltip)) << "];\n";
        std::string from = node(job.precedence(t), id);
        if (!from.empty())
            o << "  " << from << " -> " << q(id) << ";\n";
    };
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        task(t);
    for (BlockId b = 0; b < job.block_count(); ++b) {
        const Block& blk = job.block(b);
        o << "  subgraph \"cluster_" << b << "\" {\n    label="
          << q(std::string(to_string(blk.kind)) + " path of " + job.qualified_id(blk.owner))
          << "; style=dashed; color=\"#888888\"; fontsize=10;\n";
        for (TaskId x = blk.first; x < blk.first + blk.count; ++x)
            task(x);
        o << "  }\n  " << q(job.qualified_id(blk.first + blk.count - 1)) << " -> "
          << q(job.qualified_id(blk.owner))
          << " [style=dashed, color=\"#888888\", label=" << q(std::string(to_string(blk.kind)))
          << "];\n";
    }
    if (options.legend) {
        o << "  subgraph cluster_legend {\n    label=\"legend\"; style=solid; color=\"#bbbbbb\"; "
             "fontsize=10;\n"
          << "    node [shape=box, style=\"rounded,filled\", fontsize=9, width=0.9, height=0.3];\n";
        std::vector<std::pair<std::string, std::string>> keys;
        if (traced)
            keys = {
                {"done", "fillcolor=\"#b7e4c7\""},
                {"failed", "fillcolor=\"#f4a3a3\""},
                {"done after a failure", "fillcolor=\"#b7e4c7\", color=\"#c0392b\", penwidth=3"},
                {"recovery", "fillcolor=\"#b7e4c7\", color=\"#1f5fbf\", penwidth=2"},
                {"discarded",
                 "fillcolor=\"#e0e0e0\", style=\"rounded,filled,dashed\", fontcolor=\"#777777\""},
                {"abandoned while running",
                 "fillcolor=\"#f5b041\", style=\"rounded,filled,dashed\""},
                {"running", "fillcolor=\"#fff3b0\""},
                {"not reached", "fillcolor=\"#ffffff\""}};
        else
            keys = {{"human task", "fillcolor=\"#dbe9ff\""},
                    {"robot task", "fillcolor=\"#ffe3c2\""}};
        keys.push_back({"choice point (|)", "shape=diamond, fillcolor=\"#ffe9a8\", style=filled"});
        keys.push_back({"all of (&)", "shape=circle, style=solid, width=0.3, fixedsize=false"});
        keys.push_back(
            {"final task", "fillcolor=\"#ffffff\", style=\"rounded,filled,bold\", penwidth=2"});
        keys.push_back(
            {"recovery block",
             "fillcolor=\"#ffffff\", style=\"rounded,filled,dashed\", color=\"#888888\""});
        for (const auto& k : options.extra_legend)
            keys.push_back(k);
        for (std::size_t i = 0; i < keys.size(); ++i)
            o << "    \"legend" << i << "\" [label=" << q(keys[i].first) << ", " << keys[i].second
              << "];\n";
        for (std::size_t i = 1; i < keys.size(); ++i)
            o << "    \"legend" << i - 1 << "\" -> \"legend" << i << "\" [style=invis];\n";
        o << "  }\n";
    }
    o << "}\n";
    return o.str();
}

} // namespace hrcplan::verify
