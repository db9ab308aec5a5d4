#include "cli/journal.hpp"

#include "cli/digest.hpp"
#include "cli/driver.hpp"

#include <limits>
#include <set>

namespace hrcplan::cli {

namespace {

constexpr std::string_view crc_key = ",\"crc\":\"";
constexpr std::size_t crc_suffix = crc_key.size() + 8 + 2; // ,"crc":"XXXXXXXX"}

std::uint32_t chained(std::string_view payload, std::uint32_t previous) {
    std::string text = previous ? hex32(previous) : std::string();
    text += payload;
    return crc32c(text);
}

// The payload of a checksummed line whose chain starts at `previous`, or why not.
std::optional<std::string> verify_line(std::string_view line, std::uint32_t previous,
                                       std::uint32_t& crc, std::string& why) {
    if (line.size() < crc_suffix + 2 || line.front() != '{' ||
        line.substr(line.size() - 2) != "\"}" ||
        line.substr(line.size() - crc_suffix, crc_key.size()) != crc_key) {
        why =
            "no checksum: the line does not end in ,\"crc\":\"XXXXXXXX\"} (the journal is damaged)";
        return std::nullopt;
    }
    std::string payload(line.substr(0, line.size() - crc_suffix));
    payload += '}';
    std::string_view written = line.substr(line.size() - 10, 8);
    crc = chained(payload, previous);
    if (hex32(crc) != written) {
        why = "checksum mismatch (the line says " + std::string(written) + ", its text gives " +
              hex32(crc) + "): the journal is damaged";
        return std::nullopt;
    }
    return payload;
}

} // namespace

std::string journal_line(std::string_view payload, std::uint32_t previous, std::uint32_t& crc) {
    crc = chained(payload, previous);
    std::string line(payload.substr(0, payload.size() - 1)); // without its closing }
    line += crc_key;
    line += hex32(crc);
    line += "\"}";
    return line;
}

nlohmann::json journal_header(const Job& job, std::string_view job_sha256, const Scenario& s,
                              int max_failures) {
    nlohmann::json present = nlohmann::json::array(), levels = nlohmann::json::object();
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (s.present[a])
            present.push_back(job.actor(a).name);
        levels[job.actor(a).name] = s.level[a];
    }
    return {{"journal", journal_format},
            {"job", std::string(job.name())},
            {"job_sha256", std::string(job_sha256)},
            {"scenario", {{"present", present}, {"levels", levels}}},
            {"max_failures", max_failures}};
}

Result<Scenario> scenario_from_json(const Job& job, const nlohmann::json& present,
                                    const nlohmann::json& levels, bool all_levels) {
    if (!present.is_array())
        return InputError{"\"present\" must be an array of actor names"};
    if (!levels.is_object())
        return InputError{"\"levels\" must be an object of actor: level"};
    Scenario s = full_scenario(job);
    std::fill(s.present.begin(), s.present.end(), false);
    for (const auto& n : present) {
        if (!n.is_string())
            return InputError{"\"present\" must be an array of actor names, not " + n.dump()};
        auto a = job.find_actor(n.get<std::string>());
        if (!a)
            return InputError{"\"present\" names " + n.dump() + ", which the job does not have"};
        if (s.present[*a])
            return InputError{"\"present\" names " + n.dump() + " twice"};
        s.present[*a] = true;
    }
    for (ActorId a = 0; a < job.actor_count(); ++a)
        if (!s.present[a] && !job.actor(a).optional)
            return InputError{"\"present\" leaves out " + job.actor(a).name +
                              ", which is not optional"};
    std::size_t given = 0;
    for (const auto& [n, v] : levels.items()) {
        auto a = job.find_actor(n);
        if (!a)
            return InputError{"\"levels\" names \"" + n + "\", which the job does not have"};
        const Actor& actor = job.actor(*a);
        if (!v.is_number_integer())
            return InputError{"the level of " + n + " must be an integer, not " + v.dump()};
        bool fits = v.is_number_unsigned()
                        ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(actor.max_level)
                        : v.get<std::int64_t>() <= actor.max_level;
        if (!fits || v.get<std::int64_t>() < actor.min_level)
            return InputError{"the level of " + n + " is " + v.dump() + ", outside its levels " +
                              std::to_string(actor.min_level) + ".." +
                              std::to_string(actor.max_level)};
        s.level[*a] = static_cast<int>(v.get<std::int64_t>());
        ++given;
    }
    if (all_levels && given != job.actor_count())
        return InputError{"\"levels\" must give every actor's level"};
    return s;
}

JournalRead read_journal(const Job& job, std::string_view job_sha256, std::string_view bytes) {
    JournalRead r;
    r.keep = bytes.size();
    auto fail = [&](std::size_t line, std::string why) {
        r.error = std::move(why);
        r.error_line = line;
        return r;
    };
    // the torn tail: what follows the last newline
    std::size_t complete = bytes.rfind('\n');
    complete = complete == std::string_view::npos ? 0 : complete + 1;
    std::string_view tail = bytes.substr(complete);
    std::uint32_t crc = 0;
    std::size_t at = 0, number = 0;
    bool header = false;
    std::set<std::string> ids;
    while (at < complete) {
        std::size_t nl = bytes.find('\n', at);
        std::string_view line = bytes.substr(at, nl - at);
        at = nl + 1;
        ++number;
        std::string why;
        std::uint32_t next = 0;
        auto payload = verify_line(line, crc, next, why);
        if (!payload && number == 1) {
            auto old = nlohmann::json::parse(line, nullptr, false);
            if (old.is_object() && old.contains("job") && !old.contains("journal"))
                return fail(number, "no format version: a journal of an earlier hrcplan, without checksums (this "
                                    "one reads format " +
                                        std::to_string(journal_format) + ")");
        }
        if (!payload)
            return fail(number, why);
        crc = next;
        auto j = nlohmann::json::parse(*payload, nullptr, false);
        if (j.is_discarded() || !j.is_object())
            return fail(number, "not a JSON object");
        if (!header) {
            if (!j.contains("journal"))
                return fail(number, "no format version: not a journal of this hrcplan (format " +
                                        std::to_string(journal_format) + ")");
            if (!j["journal"].is_number_integer() || j["journal"] != journal_format)
                return fail(number, "journal format " + j["journal"].dump() +
                                        ", but this hrcplan reads format " +
                                        std::to_string(journal_format));
            for (const auto& [k, v] : j.items())
                if (k != "journal" && k != "job" && k != "job_sha256" && k != "scenario" &&
                    k != "max_failures")
                    return fail(number, "unknown field \"" + k + "\" in the header");
            if (!j.contains("job") || !j["job"].is_string())
                return fail(number, "the header has no \"job\" name");
            if (j["job"].get<std::string>() != job.name())
                return fail(number, "not a journal of job " + std::string(job.name()) +
                                        " (it is of job " + j["job"].dump() + ")");
            if (!j.contains("job_sha256") || !j["job_sha256"].is_string())
                return fail(number, "the header has no \"job_sha256\"");
            if (j["job_sha256"].get<std::string>() != job_sha256)
                return fail(number, "the journal was written for another text of job " +
                                        std::string(job.name()) + " (SHA-256 " +
                                        j["job_sha256"].get<std::string>() +
                                        "; the job file's is " + std::string(job_sha256) +
                                        "): the job file changed since");
            if (!j.contains("max_failures") || !j["max_failures"].is_number_integer() ||
                j["max_failures"].get<std::int64_t>() < 0 ||
                (j["max_failures"].is_number_unsigned() &&
                 j["max_failures"].get<std::uint64_t>() >
                     static_cast<std::uint64_t>(std::numeric_limits<int>::max())) ||
                j["max_failures"].get<std::int64_t>() > std::numeric_limits<int>::max())
                return fail(number, "\"max_failures\" must be an integer from 0 to " +
                                        std::to_string(std::numeric_limits<int>::max()) + ", not " +
                                        (j.contains("max_failures") ? j["max_failures"].dump()
                                                                    : "missing"));
            r.max_failures = static_cast<int>(j["max_failures"].get<std::int64_t>());
            if (!j.contains("scenario") || !j["scenario"].is_object())
                return fail(number, "the header has no \"scenario\" object");
            const auto& sj = j["scenario"];
            for (const auto& [k, v] : sj.items())
                if (k != "present" && k != "levels")
                    return fail(number, "unknown field \"" + k + "\" in the header's scenario");
            auto s = scenario_from_json(job, sj.value("present", nlohmann::json()),
                                        sj.value("levels", nlohmann::json()), true);
            if (!s.ok())
                return fail(number, "the header's scenario: " + s.error().message);
            r.scenario = s.value();
            header = true;
            continue;
        }
        auto e = parse_event(j);
        if (!e.ok())
            return fail(number, e.error().message);
        JournalEntry entry{e.value(), std::nullopt, number};
        if (j.contains("id")) {
            if (!ids.insert(j["id"].dump()).second)
                return fail(number, "the id " + j["id"].dump() + " is in the journal twice");
            entry.id = j["id"];
        }
        r.entries.push_back(std::move(entry));
    }
    if (!tail.empty()) {
        // a complete line with a stray byte where its newline was is damage, not a cut
        std::uint32_t ignored = 0;
        std::string why;
        if (tail.size() > 1 && verify_line(tail.substr(0, tail.size() - 1), crc, ignored, why))
            return fail(number + 1,
                        "a stray byte instead of the line's newline: the journal is damaged");
        r.keep = complete;
        r.torn_line = number + 1;
    }
    r.fresh = !header;
    r.last_crc = crc;
    return r;
}

} // namespace hrcplan::cli
