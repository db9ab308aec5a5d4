// Hostile input: each gives exactly one clear diagnostic and exit code 1, never a
// crash, a hang or unbounded recursion (also run under ASan and UBSan).
#include "test_util.hpp"

#include "cli/commands.hpp"

#include <filesystem>
#include <random>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

const std::string prelude = "job \"x\"\nactor H human\n";

// One error diagnostic whose message contains `needle`; the file check exits 1.
void expect_one_error(const std::string& text, const std::string& needle) {
    auto r = parse_job(text);
    EXPECT_FALSE(r.job);
    ASSERT_EQ(r.diagnostics.error_count(), 1u) << render(r.diagnostics, "t", text).substr(0, 2000);
    const Diagnostic& d = r.diagnostics.items().front();
    EXPECT_NE(d.message.find(needle), std::string::npos) << d.message;
    EXPECT_TRUE(d.pos.known());
    // the rendered caret display stays bounded whatever the line length
    EXPECT_LT(render(d, "t", text).size(), 600u);

    auto path = std::filesystem::temp_directory_path() /
                ("hrcplan-hostile-" + std::to_string(::getpid()) + ".job");
    {
        std::ofstream o(path, std::ios::binary);
        o << text;
    }
    std::ostringstream out, err;
    EXPECT_EQ(cli::run({"check", path.string()}, out, err), 1);
    std::filesystem::remove(path);
}

TEST(Hostile, HundredThousandNestedBrackets) {
    std::string text = prelude + "task T1 \"a\" by H\ntask T2 \"b\" by H after " +
                       std::string(100000, '(') + "T1" + std::string(100000, ')') + " final\n";
    expect_one_error(text, "nested deeper than 64");
}

TEST(Hostile, HundredThousandUnclosedBrackets) {
    expect_one_error(prelude + "task T2 \"b\" by H after " + std::string(100000, '(') + "\n",
                     "nested deeper than 64");
}

TEST(Hostile, FiftyMegabytesOfRandomBytes) {
    std::mt19937_64 rng(42);
    std::string text(50u << 20, '\0');
    for (auto& c : text)
        c = static_cast<char>(rng() & 0xFF);
    expect_one_error(text, "NUL byte");
}

TEST(Hostile, RandomPrintableGarbageGivesBoundedErrors) {
    std::mt19937_64 rng(7);
    const std::string alphabet = "abc task actor job \"(){}&|#\n0123456789.,";
    std::string text(1u << 20, ' ');
    for (auto& c : text)
        c = alphabet[rng() % alphabet.size()];
    auto r = parse_job(text);
    EXPECT_FALSE(r.job);
    EXPECT_GE(r.diagnostics.error_count(), 1u);
    EXPECT_LE(r.diagnostics.error_count(), max_syntax_errors);
}

// a message that quotes what it found quotes control bytes as \xNN: a job file
// cannot drive the terminal of whoever checks it
TEST(Hostile, ControlBytesInAMessageAreEscaped) {
    const std::string text = "job \"a\"\nactor H human\n\x1b[31mRED\n";
    ParseResult parsed = parse_job(text);
    ASSERT_FALSE(parsed.job);
    const std::string shown = render(parsed.diagnostics, "j\x07.job", text);
    EXPECT_EQ(shown.find('\x1b'), std::string::npos) << shown;
    EXPECT_EQ(shown.find('\x07'), std::string::npos) << shown;
    EXPECT_NE(shown.find("\\x1B"), std::string::npos) << shown;
    EXPECT_NE(shown.find("j\\x07.job:3:1:"), std::string::npos) << shown;
}

// a `final` on a task dropped as a duplicate id: one error, the duplicate, and no
// "no task is marked final" beside it (the file does mark one)
TEST(Hostile, AFinalDuplicateIsOneError) {
    expect_one_error(prelude + "task A \"a\" by H\ntask A \"b\" by H after A final\n",
                     "task id 'A' is defined twice (first at 3:6)");
}

// every command lists a broken job's diagnostics in file order, as check does
TEST(Hostile, DiagnosticsComeInFileOrderFromEveryCommand) {
    const std::string text = prelude + "task A \"a\" by H\ntask B \"b\" by H after Z\n";
    auto path = std::filesystem::temp_directory_path() /
                ("hrcplan-order-" + std::to_string(::getpid()) + ".job");
    std::ofstream(path) << text;
    for (const char* command : {"check", "verify", "simulate", "schedule", "fmt"}) {
        std::ostringstream out, err;
        EXPECT_EQ(cli::run({command, path.string()}, out, err), 1) << command;
        const std::string e = err.str() + out.str();
        const auto first = e.find(":1:1: error: no task is marked final");
        const auto second = e.find(":4:23: error: unknown task 'Z'");
        ASSERT_NE(first, std::string::npos) << command << ": " << e;
        ASSERT_NE(second, std::string::npos) << command << ": " << e;
        EXPECT_LT(first, second) << command << ": " << e;
    }
    std::filesystem::remove(path);
}

// a CRLF file's echoed line has no \x0D at its end: the CR belongs to the line break
TEST(Hostile, ACrlfLineIsEchoedWithoutItsCr) {
    const std::string text = "job \"x\"\r\nactor H human\r\ntask A \"a\" by X final\r\n";
    ParseResult parsed = parse_job(text);
    ASSERT_FALSE(parsed.job);
    const std::string shown = render(parsed.diagnostics, "j.job", text);
    EXPECT_NE(shown.find("j.job:3:15: error"), std::string::npos) << shown;
    EXPECT_NE(shown.find("  task A \"a\" by X final\n"), std::string::npos) << shown;
    EXPECT_EQ(shown.find("\\x0D"), std::string::npos) << shown;
}

// a name with a letter outside ASCII says what names may hold
TEST(Hostile, ANonAsciiLetterInANameSaysNamesAreAscii) {
    expect_one_error(std::string("job \"x\"\nactor H\xC3\xA9"
                                 "ctor human\ntask A \"a\" by H final\n"),
                     "(names are ASCII: letters, digits and _");
}

TEST(Hostile, InvalidUtf8InAString) {
    expect_one_error(prelude + "task T1 \"caf\xE9\" by H final\n", "invalid UTF-8 (byte 0xE9)");
}

TEST(Hostile, OverlongUtf8IsInvalid) {
    expect_one_error(prelude + "task T1 \"\xC0\xAF\" by H final\n", "invalid UTF-8");
}

TEST(Hostile, EmptyFile) {
    expect_one_error("", "empty file");
}

TEST(Hostile, OnlyCommentsAndBlanks) {
    expect_one_error("# nothing\n\n   \n", "empty file");
}

TEST(Hostile, NulByte) {
    expect_one_error(prelude + std::string("task T1 \"a\0b\" by H final\n", 25), "NUL byte");
}

TEST(Hostile, UnterminatedString) {
    expect_one_error(prelude + "task T1 \"Start by H final\n", "unterminated string");
}

TEST(Hostile, UnterminatedStringAtEndOfFile) {
    expect_one_error("job \"x", "unterminated string");
}

TEST(Hostile, UnterminatedBlock) {
    expect_one_error(prelude + "task T1 \"a\" by H {\n  restore {\n    task r \"r\" by H\n",
                     "expected '}'");
}

TEST(Hostile, DeeplyNestedRecoveryBlocks) {
    std::string text = prelude;
    for (int i = 0; i < 100000; ++i)
        text += "task T" + std::to_string(i) + " \"a\" by H { restore { ";
    expect_one_error(text, "nested deeper than 8");
}

TEST(Hostile, HugeNumbers) {
    expect_one_error(
        "job \"x\"\nactor H human levels 1..99999999999999999999\ntask A \"a\" by H final\n",
        "number too large");
}

TEST(Hostile, TenMegabyteLine) {
    expect_one_error(prelude + "task " + std::string(10u << 20, 'x') + " by H final\n",
                     "expected description string");
}

TEST(Hostile, ControlCharacterInString) {
    expect_one_error(prelude + "task T1 \"a\x01\" by H final\n", "control character");
}

} // namespace
