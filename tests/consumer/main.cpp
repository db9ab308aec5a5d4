// Builds a job with the C++ API, prints it, parses it back and checks it.
#include <hrcplan/builder.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/parse.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/verify/checks.hpp>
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
    std::cout << "hrcplan " << HRCPLAN_VERSION << "\n" << text << "errors: " << diagnostics.error_count() << "\n";
    return diagnostics.has_errors() ? 1 : 0;
}
