// CRC-32 against known zlib values; COBS edge cases (empty, zeros, 254/255-byte runs), bounded
// buffers and malformed input.
#include <catch2/catch.hpp>
#include <cstdint>
#include <random>
#include <vector>

#include "core/protocol/cobs.hpp"
#include "core/protocol/crc32.hpp"

using core::Status;
using namespace core::protocol;

namespace {
std::vector<std::uint8_t> bytes(const char* s) {
  std::vector<std::uint8_t> v;
  for (; *s != '\0'; ++s) {
    v.push_back(static_cast<std::uint8_t>(*s));
  }
  return v;
}
std::vector<std::uint8_t> enc(const std::vector<std::uint8_t>& in) {
  std::vector<std::uint8_t> out(cobs_max_encoded_bytes(in.size()));
  std::size_t w = 99;
  REQUIRE(cobs_encode(in.data(), in.size(), out.data(), out.size(), w) == Status::kOk);
  out.resize(w);
  for (std::uint8_t b : out) {
    REQUIRE(b != 0);
  }
  return out;
}
std::vector<std::uint8_t> dec(const std::vector<std::uint8_t>& in, Status expect = Status::kOk) {
  std::vector<std::uint8_t> out(in.size() + 1);
  std::size_t w = 99;
  REQUIRE(cobs_decode(in.data(), in.size(), out.data(), out.size(), w) == expect);
  out.resize(w);
  return out;
}
}  // namespace

TEST_CASE("crc32 matches zlib's values") {
  const auto check = bytes("123456789");
  CHECK(crc32(check.data(), check.size()) == 0xCBF43926U);
  CHECK(crc32(nullptr, 0) == 0U);
  const auto fox = bytes("The quick brown fox jumps over the lazy dog");
  CHECK(crc32(fox.data(), fox.size()) == 0x414FA339U);
  // Streaming equals one shot.
  const std::uint32_t a = crc32_update(0, fox.data(), 10);
  CHECK(crc32_update(a, fox.data() + 10, fox.size() - 10) == 0x414FA339U);
  const std::vector<std::uint8_t> zeros(32, 0);
  CHECK(crc32(zeros.data(), zeros.size()) == 0x190A55ADU);
}

TEST_CASE("cobs edge cases encode as the paper says") {
  CHECK(enc({}) == std::vector<std::uint8_t>{0x01});
  CHECK(enc({0x00}) == std::vector<std::uint8_t>{0x01, 0x01});
  CHECK(enc({0x00, 0x00}) == std::vector<std::uint8_t>{0x01, 0x01, 0x01});
  CHECK(enc({0x11, 0x22, 0x00, 0x33}) == std::vector<std::uint8_t>{0x03, 0x11, 0x22, 0x02, 0x33});
  CHECK(enc({0x11, 0x00, 0x00, 0x00}) == std::vector<std::uint8_t>{0x02, 0x11, 0x01, 0x01, 0x01});

  std::vector<std::uint8_t> run254(254);
  for (std::size_t i = 0; i < run254.size(); ++i) {
    run254[i] = static_cast<std::uint8_t>(i + 1);  // 01..FE
  }
  const auto e254 = enc(run254);
  REQUIRE(e254.size() == 255);
  CHECK(e254[0] == 0xFF);
  CHECK(dec(e254) == run254);

  std::vector<std::uint8_t> run255(255);
  for (std::size_t i = 0; i < run255.size(); ++i) {
    run255[i] = static_cast<std::uint8_t>(i + 1);  // 01..FF
  }
  const auto e255 = enc(run255);
  REQUIRE(e255.size() == 257);
  CHECK(e255[0] == 0xFF);
  CHECK(e255[255] == 0x02);
  CHECK(e255[256] == 0xFF);
  CHECK(dec(e255) == run255);

  // 254 bytes followed by a zero: the full block implies no zero, so two 0x01 codes follow.
  auto z = run254;
  z.push_back(0);
  const auto ez = enc(z);
  REQUIRE(ez.size() == 257);
  CHECK(ez[255] == 0x01);
  CHECK(ez[256] == 0x01);
  CHECK(dec(ez) == z);
}

TEST_CASE("cobs round-trips random messages of many sizes") {
  std::mt19937 rng(7);
  for (std::size_t n = 0; n < 1200; n += 1 + n / 7) {
    std::vector<std::uint8_t> m(n);
    for (auto& b : m) {
      // Plenty of zeros and long non-zero runs.
      b = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0 : 1 + rng() % 255);
    }
    const auto e = enc(m);
    CHECK(e.size() <= cobs_max_encoded_bytes(n));
    CHECK(dec(e) == m);
  }
}

TEST_CASE("cobs reports bounded buffers and malformed frames") {
  const std::vector<std::uint8_t> m = {1, 2, 3, 0, 4, 5};
  std::vector<std::uint8_t> out(4);
  std::size_t w = 99;
  CHECK(cobs_encode(m.data(), m.size(), out.data(), out.size(), w) == Status::kTooLarge);
  CHECK(w == 0);
  CHECK(cobs_encode(m.data(), m.size(), out.data(), 0, w) == Status::kTooLarge);

  const auto e = enc(m);
  std::vector<std::uint8_t> small(5);
  CHECK(cobs_decode(e.data(), e.size(), small.data(), small.size(), w) == Status::kTooLarge);
  CHECK(w == 0);

  dec({}, Status::kMalformed);                  // empty frame
  dec({0x03, 0x11}, Status::kMalformed);        // code points past the end (torn)
  dec({0x03, 0x11, 0x00}, Status::kMalformed);  // zero inside a frame
  dec({0x00}, Status::kMalformed);              // zero code
}
