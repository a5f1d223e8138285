#include <catch2/catch.hpp>
#include <filesystem>

#include "data_dir.hpp"

TEST_CASE("the real recordings folder is there and holds the index") {
  CHECK(std::filesystem::is_regular_file(test_support::data_path("SOURCES.md")));
  CHECK(std::filesystem::is_directory(test_support::data_path("Biomechanical-ToolKit+BTKData")));
}
