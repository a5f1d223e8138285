// Malformed TOML must give a clear parse error from every reader, never abort. toml++ 3.3 asserts
// on inputs like "[\n" when assert() is live; firmware/toml.hpp compiles those asserts out. This
// test builds its own copies of firmware/config.cpp and firmware/model_file.cpp with assert() live
// (-UNDEBUG, see CMakeLists.txt), so a reader that includes toml++ another way aborts here in
// every build type, not only in host-asan and fuzz builds. Inputs: the toml++ asserts found by
// fuzzing (tests/fuzz/fuzz_model_toml.cpp; one per distinct assert, plus neighbours) and a
// non-ASCII code point that hit toml++'s undefined behaviour.
#include <catch2/catch.hpp>
#include <cstddef>
#include <memory>
#include <string>

#include "core/engine/marker_model.hpp"
#include "firmware/config.hpp"
#include "firmware/model_file.hpp"

namespace {
/// All of a literal's bytes (embedded NULs included), without its terminator.
template <std::size_t N>
std::string bytes(const char (&s)[N]) {
  return std::string(s, N - 1);
}
const std::string kBad[] = {
    bytes("[\n"),     // parse_key: "is_bare_key_character(*cp) || is_string_delimiter(*cp)"
    bytes("["),       // the same at the end of the input
    bytes("[a.]\n"),  // the same after a dot
    bytes("[#\0s# ,"),
    bytes("a = [}\n"),    // parse_value: "!is_value_terminator(*cp)"
    bytes("a = [1,}\n"),  // the same after an element
    bytes("# c\n   names =[}\0[\"LASI\", \"RASI\"]\n"),
    // U+0287 where a key may start: toml++'s is_non_ascii_horizontal_whitespace reached
    // TOML_UNREACHABLE (undefined behaviour; UBSan reports it in host-asan builds).
    bytes("\xca\x87\n"),
    bytes("a = 1 \xc3\xa9\n"),
};
}  // namespace

TEST_CASE("model reader: malformed TOML is a parse error naming the file and line") {
  auto m = std::make_unique<core::engine::MarkerModel>();
  for (const std::string& text : kBad) {
    INFO("input: " << text);
    std::string error;
    CHECK_FALSE(firmware::model_from_toml(text, "bad-model.toml", *m, error));
    CHECK(error.rfind("bad-model.toml:", 0) == 0);
  }
}

TEST_CASE("daemon config: malformed TOML is a syntax error naming the file") {
  for (const std::string& text : kBad) {
    INFO("input: " << text);
    const firmware::ConfigResult r = firmware::parse_config(text, "bad-gaplessd.toml");
    REQUIRE_FALSE(r.ok());
    CHECK(r.errors.front().find("bad-gaplessd.toml") != std::string::npos);
    CHECK(r.errors.front().find("syntax") != std::string::npos);
  }
}
