// The journal's checksums now live in hrcplan::runtime (<hrcplan/runtime/digest.hpp>);
// the command line's names for them.
#pragma once

#include <hrcplan/runtime/digest.hpp>

namespace hrcplan::cli {

using runtime::crc32c;
using runtime::hex32;
using runtime::sha256_hex;

} // namespace hrcplan::cli
