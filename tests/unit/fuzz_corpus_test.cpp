// The fuzz targets (tests/fuzz/targets.hpp) on their seed corpus and on every
// crash input kept in tests/fuzz/regressions/TARGET/: what tools/fuzz.sh found
// once stays fixed, in the ordinary test run.
#include "test_util.hpp"

#include "../fuzz/targets.hpp"

#include <filesystem>
#include <functional>

using namespace hrcplan;
using namespace hrcplan::testing;
namespace fs = std::filesystem;

namespace {

std::size_t run_inputs(const std::string& target,
                       const std::function<void(std::string_view)>& body) {
    std::size_t n = 0;
    for (const char* kind : {"corpus", "regressions"}) {
        fs::path dir = fs::path(source_path("tests/fuzz")) / kind / target;
        if (!fs::is_directory(dir))
            continue;
        for (const auto& entry : fs::directory_iterator(dir)) {
            std::string data = slurp(entry.path().string());
            EXPECT_NO_THROW(body(data)) << entry.path();
            // and every prefix cut at a line end, and half of it
            for (std::size_t cut = data.find('\n'); cut != std::string::npos;
                 cut = data.find('\n', cut + 1))
                EXPECT_NO_THROW(body(std::string_view(data).substr(0, cut)))
                    << entry.path() << " cut at " << cut;
            EXPECT_NO_THROW(body(std::string_view(data).substr(0, data.size() / 2)))
                << entry.path();
            ++n;
        }
    }
    return n;
}

TEST(FuzzCorpus, TheParserRoundTripsThroughThePrinter) {
    EXPECT_GE(run_inputs("parse", fuzz::parse_print), 10u);
}

TEST(FuzzCorpus, TheEventCodecAndTheCoreHold) {
    EXPECT_GE(run_inputs("events", fuzz::events), 2u);
}

TEST(FuzzCorpus, TheJournalReaderHolds) {
    EXPECT_GE(run_inputs("journal", fuzz::journal), 2u);
}

TEST(FuzzCorpus, TheTraceReaderHolds) {
    EXPECT_GE(run_inputs("trace", fuzz::trace), 10u);
}

} // namespace
