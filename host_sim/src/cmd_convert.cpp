// `gapless convert IN OUT`: read any supported recording, write it in the format of OUT's
// extension (.c3d, .trc, .csv). Never overwrites its own input (same path or same inode), so a
// mistyped command cannot destroy a recording.
#include <sys/stat.h>
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "host_sim/commands.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim {
namespace {

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa {};
  struct stat sb {};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0) {
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  }
  std::error_code ec;
  const auto ca = std::filesystem::weakly_canonical(a, ec);
  const auto cb = std::filesystem::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

int run_convert(const std::string& in, const std::string& out, bool keep_zeros, bool quiet) {
  if (same_file(in, out)) {
    throw Error(out + ": refusing to overwrite the input file " + in);
  }
  io::ReadOptions opt;
  opt.zero_is_missing = !keep_zeros;
  const Recording r = io::read_recording(in, opt);
  io::write_recording(r, out);
  if (!quiet) {
    std::printf("%s (%s, %zu markers, %zu frames) -> %s\n", in.c_str(), r.format.c_str(),
                r.marker_count(), r.frame_count(), out.c_str());
    for (const std::string& w : r.warnings) {
      std::printf("  warning: %s\n", w.c_str());
    }
  }
  return 0;
}

}  // namespace

void add_convert_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "convert", "Convert a recording; the output format follows OUT's extension (.c3d .trc .csv)");
  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto keep_zeros = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("IN", *in, "Input recording (any format `gapless info` reads)")->required();
  cmd->add_option("OUT", *out, "Output file: .c3d, .trc (OpenSim dialect) or .csv (wide CSV)")
      ->required();
  cmd->add_flag("--keep-zeros", *keep_zeros, "Treat exact 0,0,0 as a position, not as missing");
  cmd->add_flag("-q,--quiet", *quiet, "Print nothing on success");
  cmd->callback([&exit_code, in, out, keep_zeros, quiet] {
    exit_code = run_convert(*in, *out, *keep_zeros, *quiet);
  });
}

}  // namespace host_sim
