// libFuzzer entry point: see targets.hpp (hrcplan::fuzz::parse_print).
#include "targets.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    hrcplan::fuzz::parse_print(std::string_view(reinterpret_cast<const char*>(data), size));
    return 0;
}
