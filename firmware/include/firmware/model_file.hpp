// Marker model files: the TOML format of docs/MODEL_FORMAT.md, read and written in one place.
// gaplessd reads the model named in its config with it at start; the host tool (`gapless model`,
// `clean`, `sim`, `demo`, through host_sim/engine/model_io.hpp) reads and writes with it too, so
// the box and the desktop can never disagree about a model file.
// Configure phase only: allocates (strings, the TOML tree); never called from the loop.
// Cost: O(file size). Units: mm (positions, distances, noise), Hz.
#pragma once

#include <cstddef>
#include <string>

#include "core/engine/marker_model.hpp"

namespace firmware {

/// TOML text of a model (stable order, comments explaining every field).
[[nodiscard]] std::string model_to_toml(const core::engine::MarkerModel& m);

/// Parses TOML text; `name` stands for the file in messages. On any problem returns false, leaves
/// `out` unspecified and sets `error` to one line naming the file, the line and the field
/// ("model.toml:12: field 'noise_mm' must be a number").
[[nodiscard]] bool model_from_toml(const std::string& text, const std::string& name,
                                   core::engine::MarkerModel& out, std::string& error);

/// Reads and parses a file (errors as above; an unreadable file names the path and the reason).
[[nodiscard]] bool read_model_file(const std::string& path, core::engine::MarkerModel& out,
                                   std::string& error);

/// Marker i's name as a string.
[[nodiscard]] std::string model_marker_name(const core::engine::MarkerModel& m, std::size_t i);

}  // namespace firmware
