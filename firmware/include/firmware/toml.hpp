// The one way gapless includes toml++ (firmware config, marker model file, host_sim fault
// profiles): never include <toml++/toml.h> directly. toml++ 3.3 checks its own parser state with
// TOML_ASSERT / TOML_ASSERT_ASSUME, which are assert() in builds without NDEBUG (host-asan, fuzz)
// and fire on bad input such as "[\n" (parse_key asserts a key character before it checks one),
// aborting the program. The parser's own checks right after those asserts report the problem as a
// toml::parse_error, which is what release builds do, so here the asserts are compiled out in
// every build, and the "assume" form never becomes an optimiser assumption (clang's
// __builtin_assume on a false condition is undefined behaviour; gcc 12 has none).
// Callers: firmware/config.cpp, firmware/model_file.cpp, host_sim/src/engine/faults.cpp.
// Cost: none at run time (preprocessor only).
#pragma once

#ifdef TOML_ASSERT
#error "include firmware/toml.hpp before anything else that includes toml++"
#endif

// Without NDEBUG toml++ uses TOML_ASSERT if defined (its default is assert(expr)), and defines
// TOML_ASSERT_ASSUME(expr) as TOML_ASSERT(expr): both become no-ops.
#define TOML_ASSERT(expr) static_cast<void>(0)

#if defined(NDEBUG) && defined(__clang__)
// With NDEBUG toml++ defines TOML_ASSERT_ASSUME(expr) as TOML_ASSUME(expr), and TOML_ASSUME as
// __builtin_assume on clang; neither can be overridden, so the builtin's name is, while toml++'s
// code is expanded (header-only: all of it is expanded here).
#pragma push_macro("__builtin_assume")
#define __builtin_assume(...) static_cast<void>(0)
#include <toml++/toml.h>
#pragma pop_macro("__builtin_assume")
#else
#include <toml++/toml.h>
#endif
