// The JSON codec (hrcplan/runtime/json.hpp): the line protocol's events and
// outputs, and the journal's header and scenario.
#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/json.hpp>

#include <algorithm>
#include <climits>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace hrcplan::runtime {

namespace {

// A validating pass over the text before any value is built: nlohmann's SAX
// parser is iterative, and this handler keeps one small frame an open array or
// object, refusing the text at the first frame past max_json_depth.
struct Checker : nlohmann::json_sax<nlohmann::json> {
    std::vector<std::set<std::string>> keys; ///< one set per open object
    std::vector<bool> is_object;             ///< the open arrays and objects
    std::string why;

    bool null() override { return true; }
    bool boolean(bool) override { return true; }
    bool number_integer(number_integer_t) override { return true; }
    bool number_unsigned(number_unsigned_t) override { return true; }
    bool number_float(number_float_t, const string_t&) override { return true; }
    bool string(string_t&) override { return true; }
    bool binary(binary_t&) override { return true; }
    bool open(bool object) {
        if (is_object.size() >= max_json_depth) {
            why = "nested deeper than " + std::to_string(max_json_depth) + " arrays or objects";
            return false;
        }
        is_object.push_back(object);
        if (object)
            keys.emplace_back();
        return true;
    }
    bool start_object(std::size_t) override { return open(true); }
    bool start_array(std::size_t) override { return open(false); }
    bool end_object() override {
        keys.pop_back();
        is_object.pop_back();
        return true;
    }
    bool end_array() override {
        is_object.pop_back();
        return true;
    }
    bool key(string_t& k) override {
        if (!keys.back().insert(k).second) {
            why = "the key " + shown_json(nlohmann::json(k)) + " appears twice in an object";
            return false;
        }
        return true;
    }
    bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
        why = "not JSON";
        return false;
    }
};

} // namespace

std::string shown_json(const nlohmann::json& v) {
    // serialised without recursion, and only as far as the message shows it: a
    // value that a library user built as deep or as large as memory allows is safe
    constexpr std::size_t limit = 60;
    using json = nlohmann::json;
    auto dumped = [](const json& x) {
        return x.dump(-1, ' ', false, json::error_handler_t::replace);
    };
    std::string text;
    auto scalar = [&](const json& x) {
        if (x.is_string() && x.get_ref<const std::string&>().size() > limit)
            text += dumped(json(x.get_ref<const std::string&>().substr(0, limit + 4)));
        else
            text += dumped(x);
    };
    struct Frame {
        const json* container;
        json::const_iterator at;
        bool first;
    };
    std::vector<Frame> stack;
    auto visit = [&](const json& x) {
        if (x.is_structured()) {
            text += x.is_object() ? '{' : '[';
            stack.push_back({&x, x.cbegin(), true});
        } else {
            scalar(x);
        }
    };
    visit(v);
    while (!stack.empty() && text.size() <= limit) {
        Frame& f = stack.back();
        if (f.at == f.container->cend()) {
            text += f.container->is_object() ? '}' : ']';
            stack.pop_back();
            continue;
        }
        if (!f.first)
            text += ',';
        f.first = false;
        if (f.container->is_object()) {
            text += dumped(json(f.at.key()));
            text += ':';
        }
        const json& x = *f.at;
        ++f.at;
        visit(x); // may grow the stack: f is not used after this
    }
    if (text.size() > limit) {
        std::size_t cut = limit;
        while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0u) == 0x80u)
            --cut; // not inside a UTF-8 sequence: the error line is dumped as JSON
        text = text.substr(0, cut) + "...";
    }
    return text;
}

nlohmann::json parse_json(std::string_view text, std::string* why) {
    auto refuse = [&](std::string reason) {
        if (why)
            *why = std::move(reason);
        return nlohmann::json(nlohmann::json::value_t::discarded);
    };
    if (text.find('\0') != std::string_view::npos)
        return refuse("not JSON: a NUL byte");
    Checker checker;
    bool valid = false;
    try {
        valid =
            nlohmann::json::sax_parse(text, &checker, nlohmann::json::input_format_t::json, true);
    } catch (const nlohmann::json::exception&) {
        valid = false;
    }
    if (!valid)
        return refuse(checker.why.empty() ? "not JSON" : checker.why);
    auto j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded())
        return refuse("not JSON");
    return j;
}

std::string EventId::text() const {
    return to_json(*this).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Result<Event> parse_event(const nlohmann::json& j) {
    if (!j.is_object())
        return InputError{"not a JSON object"};
    if (j.contains("id") && !j["id"].is_string() && !j["id"].is_number_integer())
        return InputError{"\"id\" is a string or an integer"};
    if (!j.contains("event"))
        return InputError{"no \"event\""};
    if (!j["event"].is_string())
        return InputError{"\"event\" must be a string, not " + shown_json(j["event"])};
    const std::string event = j["event"].get<std::string>();
    // every field an event may have; anything else is refused, so that a typo
    // ("kine") is an error rather than a default
    const std::vector<std::string_view>* fields = nullptr;
    static const std::vector<std::string_view> task_fields{"event", "id", "task"};
    static const std::vector<std::string_view> failed_fields{"event", "id", "task", "kind"};
    static const std::vector<std::string_view> actor_fields{"event", "id", "actor"};
    static const std::vector<std::string_view> level_fields{"event", "id", "human", "level"};
    if (event == "succeeded")
        fields = &task_fields;
    else if (event == "failed")
        fields = &failed_fields;
    else if (event == "actor_lost" || event == "actor_joined")
        fields = &actor_fields;
    else if (event == "level_changed")
        fields = &level_fields;
    else
        return InputError{"unknown event " + shown_json(j["event"])};
    for (const auto& [key, value] : j.items())
        if (std::find(fields->begin(), fields->end(), key) == fields->end())
            return InputError{"unknown field " + shown_json(nlohmann::json(key)) + " in a \"" +
                              event + "\" event"};
    auto str = [&](const char* key) -> Result<std::string> {
        if (!j.contains(key))
            return InputError{"\"" + event + "\" needs a \"" + key + "\""};
        if (!j[key].is_string())
            return InputError{"\"" + std::string(key) + "\" must be a string, not " +
                              shown_json(j[key])};
        return j[key].get<std::string>();
    };
    if (event == "succeeded" || event == "failed") {
        auto task = str("task");
        if (!task.ok())
            return task.error();
        if (event == "succeeded")
            return Event{Succeeded{task.value()}};
        auto kind = str("kind");
        if (!kind.ok())
            return kind.error();
        if (kind.value() != "restorable" && kind.value() != "non_restorable")
            return InputError{"\"kind\" is \"restorable\" or \"non_restorable\", not " +
                              shown_json(j["kind"])};
        return Event{Failed{task.value(), kind.value() == "restorable"
                                              ? FailureKind::restorable
                                              : FailureKind::non_restorable}};
    }
    if (event == "actor_lost" || event == "actor_joined") {
        auto actor = str("actor");
        if (!actor.ok())
            return actor.error();
        return event == "actor_lost" ? Event{ActorLost{actor.value()}}
                                     : Event{ActorJoined{actor.value()}};
    }
    auto human = str("human");
    if (!human.ok())
        return human.error();
    if (!j.contains("level"))
        return InputError{"\"level_changed\" needs a \"level\""};
    const auto& level = j["level"];
    if (!level.is_number_integer())
        return InputError{"\"level\" must be an integer, not " + shown_json(level)};
    // no narrowing: 4294967297 is not level 1 (the human's range is the core's check)
    if (level.is_number_unsigned()
            ? level.get<std::uint64_t>() > static_cast<std::uint64_t>(INT_MAX)
            : level.get<std::int64_t>() > INT_MAX || level.get<std::int64_t>() < INT_MIN)
        return InputError{"\"level\" " + shown_json(level) + " is out of range"};
    return Event{LevelChanged{human.value(), static_cast<int>(level.get<std::int64_t>())}};
}

std::optional<EventId> event_id(const nlohmann::json& j) {
    if (!j.is_object() || !j.contains("id"))
        return std::nullopt;
    const auto& id = j["id"];
    if (id.is_string())
        return EventId(id.get<std::string>());
    if (id.is_number_unsigned())
        return EventId(id.get<std::uint64_t>());
    if (id.is_number_integer())
        return EventId(id.get<std::int64_t>());
    return std::nullopt;
}

nlohmann::json to_json(const Event& e) {
    struct V {
        nlohmann::json operator()(const Succeeded& x) const {
            return {{"event", "succeeded"}, {"task", x.task}};
        }
        nlohmann::json operator()(const Failed& x) const {
            return {
                {"event", "failed"}, {"task", x.task}, {"kind", std::string(to_string(x.kind))}};
        }
        nlohmann::json operator()(const ActorLost& x) const {
            return {{"event", "actor_lost"}, {"actor", x.actor}};
        }
        nlohmann::json operator()(const ActorJoined& x) const {
            return {{"event", "actor_joined"}, {"actor", x.actor}};
        }
        nlohmann::json operator()(const LevelChanged& x) const {
            return {{"event", "level_changed"}, {"human", x.human}, {"level", x.level}};
        }
    };
    return std::visit(V{}, e);
}

nlohmann::json to_json(const EventId& id) {
    return std::visit([](const auto& v) { return nlohmann::json(v); }, id.value());
}

nlohmann::json to_json(const Output& o, std::optional<std::size_t> line) {
    struct V {
        std::optional<std::size_t> line;
        nlohmann::json operator()(const ScenarioChosen& x) const {
            nlohmann::json present = nlohmann::json::array(), levels = nlohmann::json::object();
            for (const auto& n : x.present)
                present.push_back(n);
            for (const auto& [n, l] : x.levels)
                levels[n] = l;
            return {{"event", "scenario"},
                    {"scenario", {{"present", present}, {"levels", levels}}},
                    {"description", x.description}};
        }
        nlohmann::json operator()(const Start& x) const {
            return {{"event", "start"},
                    {"task", x.task},
                    {"actor", x.actor},
                    {"description", x.description}};
        }
        nlohmann::json operator()(const Discarded& x) const {
            return {{"event", "discarded"}, {"task", x.task}, {"why", x.why}};
        }
        nlohmann::json operator()(const Recovery& x) const {
            return {{"event", "recovery"}, {"task", x.task}, {"serves", x.serves}};
        }
        nlohmann::json operator()(const Abandoned& x) const {
            return {{"event", "abandoned"}, {"task", x.task}, {"actor", x.actor}, {"why", x.why}};
        }
        nlohmann::json operator()(const FailureBound& x) const {
            return {{"event", "failure_bound"}, {"why", x.why}};
        }
        nlohmann::json operator()(const Finished& x) const {
            return {{"event", "finished"}, {"task", x.task}};
        }
        nlohmann::json operator()(const Blocked& x) const {
            return {{"event", "blocked"}, {"why", x.why}};
        }
        nlohmann::json with_line(nlohmann::json j) const {
            if (line)
                j["line"] = *line;
            return j;
        }
        nlohmann::json operator()(const Accepted& x) const {
            return with_line({{"event", "accepted"}, {"id", to_json(x.id)}});
        }
        nlohmann::json operator()(const Duplicate& x) const {
            return with_line({{"event", "duplicate"}, {"id", to_json(x.id)}});
        }
        nlohmann::json operator()(const Resumed& x) const {
            return {{"event", "resumed"}, {"events", x.events}};
        }
        nlohmann::json operator()(const Running& x) const {
            return {{"event", "running"}, {"task", x.task}, {"actor", x.actor}};
        }
    };
    return std::visit(V{line}, o);
}

nlohmann::json scenario_json(const Job& job, const Scenario& s) {
    nlohmann::json present = nlohmann::json::array(), levels = nlohmann::json::object();
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (s.present[a])
            present.push_back(job.actor(a).name);
        levels[job.actor(a).name] = s.level[a];
    }
    return {{"present", present}, {"levels", levels}};
}

nlohmann::json journal_header(const Job& job, std::string_view job_sha256, const Scenario& s,
                              int max_failures) {
    return {{"journal", journal_format},
            {"job", std::string(job.name())},
            {"job_sha256", std::string(job_sha256)},
            {"scenario", scenario_json(job, s)},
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
            return InputError{"\"present\" must be an array of actor names, not " + shown_json(n)};
        auto a = job.find_actor(n.get<std::string>());
        if (!a)
            return InputError{"\"present\" names " + shown_json(n) +
                              ", which the job does not have"};
        if (s.present[*a])
            return InputError{"\"present\" names " + shown_json(n) + " twice"};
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
            return InputError{"the level of " + n + " must be an integer, not " + shown_json(v)};
        bool fits = v.is_number_unsigned()
                        ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(actor.max_level)
                        : v.get<std::int64_t>() <= actor.max_level;
        if (!fits || v.get<std::int64_t>() < actor.min_level)
            return InputError{"the level of " + n + " is " + shown_json(v) +
                              ", outside its levels " + std::to_string(actor.min_level) + ".." +
                              std::to_string(actor.max_level)};
        s.level[*a] = static_cast<int>(v.get<std::int64_t>());
        ++given;
    }
    if (all_levels && given != job.actor_count())
        return InputError{"\"levels\" must give every actor's level"};
    return s;
}

} // namespace hrcplan::runtime
