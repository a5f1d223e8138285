// C3D reader and writer: the binary motion-capture format (c3d.org) in all three processor
// flavours (Intel, DEC VAX-float, SGI/MIPS big-endian), int16 or float point data.
// Callers: `gapless info` / `convert`, the simulator's replay, tests, the fuzz target.
// Cost: O(file size) time; read memory = the decoded Recording (18 bytes per sample) plus a
// bounded ~1 MiB read buffer, every allocation bounded by what the file actually holds;
// write_c3d streams frames through a fixed buffer, write_c3d_bytes builds the whole file.
// Units: Recording positions are mm (converted from POINT:UNITS on read; written as "mm").
// Rules followed (and the damaged real files they come from) are in docs FORMATS.md; every
// non-fatal oddity becomes one line in Recording::warnings, the rest a host_sim::Error
// "<file>: <reason>".
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "host_sim/recording.hpp"

namespace host_sim::io {

struct C3dReadOptions {
  bool zero_is_missing = true;  // exact 0,0,0 = missing (old Vicon / Qualisys convention)
  // Drop POINTs that Vicon lists as model outputs (POINT:ANGLES, FORCES, MOMENTS, POWERS,
  // SCALARS, REACTIONS): they are computed joint angles etc., not markers.
  bool skip_model_outputs = true;
};

/// Reads a C3D file; throws host_sim::Error("<path>: <reason>") when it cannot be read.
[[nodiscard]] Recording read_c3d(const std::string& path, const C3dReadOptions& opt = {});

/// Same from memory; `name_for_errors` starts every error message.
[[nodiscard]] Recording read_c3d_bytes(const std::uint8_t* data, std::size_t size,
                                       const std::string& name_for_errors,
                                       const C3dReadOptions& opt = {});

/// Writes Intel float C3D (see c3d_write.cpp for the layout); throws host_sim::Error.
void write_c3d(const Recording& r, const std::string& path);

/// The bytes write_c3d would write.
[[nodiscard]] std::vector<std::uint8_t> write_c3d_bytes(const Recording& r);

}  // namespace host_sim::io
