// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF): the same
// value as zlib's crc32(). Table-driven with a table built at compile time.
// Callers: the wire codec (core/protocol/wire.hpp), tests. Cost: one table lookup per byte.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace core::protocol {

namespace detail {
constexpr std::array<std::uint32_t, 256> make_crc32_table() noexcept {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256U; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) {
      c = (c & 1U) != 0U ? (0xEDB88320U ^ (c >> 1U)) : (c >> 1U);
    }
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();
}  // namespace detail

/// Continues a CRC: crc32_update(crc32_update(0, a), b) == crc32(a + b), as zlib's crc32().
[[nodiscard]] constexpr std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* data,
                                                   std::size_t len) noexcept {
  std::uint32_t c = crc ^ 0xFFFFFFFFU;
  for (std::size_t i = 0; i < len; ++i) {
    c = detail::kCrc32Table[(c ^ data[i]) & 0xFFU] ^ (c >> 8U);
  }
  return c ^ 0xFFFFFFFFU;
}

[[nodiscard]] constexpr std::uint32_t crc32(const std::uint8_t* data, std::size_t len) noexcept {
  return crc32_update(0U, data, len);
}

}  // namespace core::protocol
