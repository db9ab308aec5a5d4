// Builds a job with the C++ API, prints it, parses it back and checks it; runs
// it in a hrcplan::runtime Cell, its outputs through the JSON codec; and
// verifies it (verify_job: the explorer on every scenario).
#include <hrcplan/builder.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/parse.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/runtime/cell.hpp>
#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/json.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/verify_job.hpp>
#include <hrcplan/version.hpp>

#include <iostream>

int main() {
    using hrcplan::TaskDef;
    auto built = hrcplan::JobBuilder("consumer")
                     .human("H", 1, 2)
                     .robot("R", true)
                     .task(TaskDef("A", "Place", "R"))
                     .task(TaskDef("B", "Place by hand", "H"))
                     .task(TaskDef("C", "Finish", "H").after("A | B").final())
                     .build();
    if (!built.job) {
        std::cerr << hrcplan::render(built.diagnostics, "<builder>");
        return 1;
    }
    std::string text = hrcplan::print(*built.job);
    auto parsed = hrcplan::parse_job(text);
    if (!parsed.job || !(*parsed.job == *built.job)) {
        std::cerr << "round trip failed\n";
        return 1;
    }
    auto diagnostics = hrcplan::verify::check_job(*parsed.job);
    std::cout << "hrcplan " << HRCPLAN_VERSION << "\n"
              << text << "errors: " << diagnostics.error_count() << "\n";
    if (diagnostics.has_errors())
        return 1;
    auto cell = hrcplan::runtime::Cell::open(*parsed.job, hrcplan::runtime::sha256_hex(text));
    if (!cell.ok()) {
        std::cerr << cell.error().message << "\n";
        return 1;
    }
    for (const auto& o : cell.value().opening())
        std::cout << hrcplan::runtime::to_json(o).dump() << "\n";
    auto event =
        hrcplan::runtime::parse_event(nlohmann::json::parse(R"({"event":"succeeded","task":"A"})"));
    if (!event.ok() || !cell.value().apply(event.value(), 1).ok()) {
        std::cerr << "the runtime did not take A's completion\n";
        return 1;
    }
    // the whole verification, as `hrcplan verify --engine explore` does it
    hrcplan::verify::VerifyOptions options;
    options.spin = false;
    options.max_failures = 1;
    auto report = hrcplan::verify::verify_job(*parsed.job, options);
    std::cout << "verify: " << hrcplan::verify::to_string(report.verdict) << ", "
              << report.scenarios.size() << " scenarios, " << report.explored << " states\n";
    // the robot is optional: losing it during A leaves B, so the job holds
    if (report.verdict != hrcplan::verify::Verdict::holds || report.scenarios.empty() ||
        report.explored == 0)
        return 1;
    // and with K = 1 and the robot's path as the only way, a lost robot blocks it
    auto fragile = hrcplan::JobBuilder("fragile")
                       .human("H", 1, 1)
                       .robot("R", true)
                       .task(TaskDef("A", "Place", "R"))
                       .task(TaskDef("C", "Finish", "H").after("A").final())
                       .build();
    if (!fragile.job)
        return 1;
    auto broken = hrcplan::verify::verify_job(*fragile.job, options);
    std::cout << "fragile: " << hrcplan::verify::to_string(broken.verdict) << "\n";
    return broken.verdict == hrcplan::verify::Verdict::violated && !broken.counterexamples().empty()
               ? 0
               : 1;
}
