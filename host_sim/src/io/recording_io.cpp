// Format dispatch by content. The extension only breaks ties, because real files lie about it
// (MoGapFill's gait-raw.c3d is CSV text).
#include "host_sim/io/recording_io.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"
#include "host_sim/io/text_formats.hpp"
#include "host_sim/io/trc.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return ext;
}

// Does the line look like a row of numbers (NaN and empty cells allowed, at least one number)?
bool numeric_line(std::string_view line) {
  std::vector<std::string_view> fields;
  lex::split_fields(line, lex::guess_delimiter(line), fields);
  bool any = false;
  for (const std::string_view f : fields) {
    double v = 0.0;
    const lex::Cell c = lex::parse_cell(f, v);
    if (c == lex::Cell::kBad) {
      return false;
    }
    any = any || c == lex::Cell::kNumber;
  }
  return any;
}

bool looks_like_text(std::string_view bytes) {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 4096);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c == 0 || (c < 32 && c != '\t' && c != '\n' && c != '\r' && c != '\f' && c != '\v')) {
      return false;
    }
  }
  return true;
}

}  // namespace

const char* to_string(FileFormat f) noexcept {
  switch (f) {
    case FileFormat::kUnknown:
      return "unknown";
    case FileFormat::kC3d:
      return "c3d";
    case FileFormat::kTrc:
      return "trc";
    case FileFormat::kViconCsv:
      return "vicon-csv";
    case FileFormat::kQualisysTsv:
      return "qualisys-tsv";
    case FileFormat::kWideCsv:
      return "wide-csv";
    case FileFormat::kHeaderlessCsv:
      return "csv";
  }
  return "unknown";
}

FileFormat sniff_format(std::string_view bytes) noexcept {
  try {
    if (bytes.size() >= 512 && static_cast<unsigned char>(bytes[1]) == 0x50 &&
        !looks_like_text(bytes.substr(0, 512))) {
      return FileFormat::kC3d;
    }
    if (!looks_like_text(bytes)) {
      // Binary but no C3D magic: let the C3D reader say why if it was meant to be one.
      return bytes.size() >= 2 && static_cast<unsigned char>(bytes[1]) == 0x50
                 ? FileFormat::kC3d
                 : FileFormat::kUnknown;
    }
    const std::vector<lex::Line> lines = lex::split_lines(bytes.substr(0, 1 << 16));
    std::size_t i = 0;
    while (i < lines.size() && lex::is_blank(lines[i].text)) {
      ++i;
    }
    if (i == lines.size()) {
      return FileFormat::kUnknown;
    }
    const std::string_view first = lex::trim(lines[i].text);
    if (lex::istarts_with(first, "PathFileType") || lex::istarts_with(first, "DataRate")) {
      return FileFormat::kTrc;
    }
    if (lex::istarts_with(first, "NO_OF_FRAMES")) {
      return FileFormat::kQualisysTsv;
    }
    for (std::size_t k = i; k < lines.size() && k < i + 64; ++k) {
      std::vector<std::string_view> fields;
      lex::split_fields(lines[k].text, lex::guess_delimiter(lines[k].text), fields);
      const std::string_view f0 = lex::trim(fields[0]);
      if (lex::iequals(f0, "Trajectories")) {
        return FileFormat::kViconCsv;
      }
      if (f0 == "NO_OF_FRAMES") {
        return FileFormat::kQualisysTsv;
      }
    }
    if (lex::istarts_with(first, "Frame,Time,") || lex::iequals(first, "Frame,Time")) {
      return FileFormat::kWideCsv;
    }
    if (numeric_line(first)) {
      return FileFormat::kHeaderlessCsv;
    }
  } catch (...) {
    // Out of memory while sniffing: say "unknown"; the caller reports it.
  }
  return FileFormat::kUnknown;
}

std::string read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(path + ": is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error(path + ": cannot open: " + std::strerror(errno));
  }
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw Error(path + ": read error");
  }
  return bytes;
}

void write_file_bytes(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw Error(path + ": cannot create: " + std::strerror(errno));
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    throw Error(path + ": write failed");
  }
}

Recording read_recording_bytes(std::string_view bytes, const std::string& name,
                               const ReadOptions& opt) {
  if (bytes.empty()) {
    throw Error(name + ": empty file (0 bytes)");
  }
  const std::string ext = lower_extension(name);
  const TextReadOptions topt{opt.zero_is_missing};
  Recording r;
  switch (sniff_format(bytes)) {
    case FileFormat::kC3d: {
      C3dReadOptions copt;
      copt.zero_is_missing = opt.zero_is_missing;
      return read_c3d_bytes(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), name,
                            copt);
    }
    case FileFormat::kTrc:
      r = read_trc_text(bytes, name, TrcReadOptions{opt.zero_is_missing});
      break;
    case FileFormat::kViconCsv:
      r = read_vicon_csv_text(bytes, name, topt);
      break;
    case FileFormat::kQualisysTsv:
      r = read_qualisys_tsv_text(bytes, name, topt);
      break;
    case FileFormat::kWideCsv:
      r = read_wide_csv_text(bytes, name, topt);
      break;
    case FileFormat::kHeaderlessCsv:
      r = read_headerless_csv_text(bytes, name, topt);
      break;
    case FileFormat::kUnknown:
      if (ext == ".c3d") {
        throw Error(name + ": not a C3D file (byte 2 is not 0x50) and not a known text format");
      }
      throw Error(name + ": unrecognised recording format (expected C3D, TRC, Vicon CSV, " +
                  "Qualisys TSV or numeric CSV)");
  }
  if (ext == ".c3d") {
    r.warnings.insert(r.warnings.begin(), "named .c3d but the content is " + std::string(r.format) +
                                              " text; read as " + r.format);
  }
  return r;
}

Recording read_recording(const std::string& path, const ReadOptions& opt) {
  const std::string bytes = read_file_bytes(path);
  return read_recording_bytes(bytes, path, opt);
}

void write_recording(const Recording& r, const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".trc") {
    write_trc(r, path);
  } else if (ext == ".csv") {
    write_wide_csv(r, path);
  } else if (ext == ".c3d") {
    write_c3d(r, path);
  } else {
    throw Error(path + ": unknown output extension \"" + ext + "\" (use .c3d, .trc or .csv)");
  }
}

}  // namespace host_sim::io
