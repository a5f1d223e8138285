// Format dispatch: read any supported recording by sniffing its content, write by extension.
// Callers: every `gapless` command that takes a recording, tests. Cost: the whole file is read
// into memory once, then parsed by one reader (linear). Units: mm in the Recording.
//
// Sniffing (the extension is only a tie-breaker): C3D = byte 1 is 0x50 (header "parameter
// block" marker) in a file of at least one 512-byte block; TRC = a "PathFileType" first line or a
// "DataRate" key line; Vicon Nexus CSV = a "Trajectories" section title; Qualisys TSV = a
// NO_OF_FRAMES key line; wide CSV = a "Frame,Time," header; headerless CSV = a first line of
// numbers/NaN/empty cells. A CSV named .c3d (MoGapFill's gait-raw.c3d) is read as CSV with a
// warning. Anything else is rejected with host_sim::Error naming the file and the reason.
#pragma once

#include <string>
#include <string_view>

#include "host_sim/recording.hpp"

namespace host_sim::io {

struct ReadOptions {
  bool zero_is_missing = true;  // exact 0,0,0 = missing, in every format that can hold zeros
};

enum class FileFormat : unsigned char {
  kUnknown,
  kC3d,
  kTrc,
  kViconCsv,
  kQualisysTsv,
  kWideCsv,
  kHeaderlessCsv,
};

[[nodiscard]] const char* to_string(FileFormat f) noexcept;

/// What the content looks like (never throws).
[[nodiscard]] FileFormat sniff_format(std::string_view bytes) noexcept;

[[nodiscard]] Recording read_recording(const std::string& path, const ReadOptions& opt = {});
/// Same dispatch on bytes already in memory; `name` is used in messages and for the
/// extension tie-break.
[[nodiscard]] Recording read_recording_bytes(std::string_view bytes, const std::string& name,
                                             const ReadOptions& opt = {});

/// By the extension of `path` (case-insensitive): .c3d, .trc, .csv (wide CSV). Throws
/// host_sim::Error for any other extension or when the file cannot be written.
void write_recording(const Recording& r, const std::string& path);

/// The whole file as bytes; host_sim::Error naming the file when it cannot be read.
[[nodiscard]] std::string read_file_bytes(const std::string& path);
/// Writes (replaces) a file; host_sim::Error naming the file on failure.
void write_file_bytes(const std::string& path, std::string_view bytes);

}  // namespace host_sim::io
