// Built by hand from `pkg-config --cflags --libs hrcplan-verify` alone (no CMake):
// the static libraries link, Z3 included.
#include <hrcplan/parse.hpp>
#include <hrcplan/verify/checks.hpp>

#include <iostream>

int main() {
    auto parsed = hrcplan::parse_job("job \"pc\"\nactor H human\ntask A \"a\" by H final\n");
    if (!parsed.job)
        return 1;
    auto diagnostics = hrcplan::verify::check_job(*parsed.job);
    std::cout << "pkg-config verify: errors " << diagnostics.error_count() << "\n";
    return diagnostics.has_errors() ? 1 : 0;
}
