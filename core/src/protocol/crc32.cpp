// The CRC-32 is constexpr and lives in its header; this unit checks the table at compile time.
#include "core/protocol/crc32.hpp"

namespace core::protocol {
namespace {
constexpr std::uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
static_assert(crc32(kCheck, sizeof kCheck) == 0xCBF43926U, "CRC-32/IEEE check value");
static_assert(detail::kCrc32Table[1] == 0x77073096U, "CRC-32 table");
}  // namespace
}  // namespace core::protocol
