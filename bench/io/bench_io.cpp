// bench_io: write and read a synthetic recording (default 10 min at 200 Hz, 100 markers =
// 120000 frames) in each registered file format; prints a Markdown table of time, throughput
// and peak memory. Each operation runs in its own child process so that its peak RSS
// (getrusage via wait4) is its own: for a write it holds the recording plus the writer's
// buffers, for a read the decoded recording plus the reader's buffers. Timing is the best of
// --reps runs with the file in the page cache (warm), as wall time and as the process's CPU
// time (user + system; on a shared, loaded machine the CPU time is the stable figure).
// Not a test: nothing is asserted.
// Usage: bench_io [--frames N] [--markers M] [--reps R] [--dir D] [--format NAME]
// To add a format, append an entry to kFormats.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"
#include "host_sim/io/trc.hpp"
#include "host_sim/recording.hpp"

namespace {

using host_sim::Recording;
using host_sim::SampleState;

struct Format {
  const char* name;
  const char* extension;
  void (*write)(const Recording&, const std::string&);
  Recording (*read)(const std::string&);
};

const Format kFormats[] = {
    {"C3D", ".c3d", [](const Recording& r, const std::string& p) { host_sim::io::write_c3d(r, p); },
     [](const std::string& p) { return host_sim::io::read_c3d(p); }},
    {"TRC", ".trc", [](const Recording& r, const std::string& p) { host_sim::io::write_trc(r, p); },
     [](const std::string& p) { return host_sim::io::read_trc(p); }},
    {"wide-CSV", ".csv",
     [](const Recording& r, const std::string& p) { host_sim::io::write_wide_csv(r, p); },
     [](const std::string& p) { return host_sim::io::read_recording(p); }},
};

struct Options {
  std::size_t frames = 120000;
  std::size_t markers = 100;
  int reps = 3;
  std::string dir = std::filesystem::temp_directory_path().string();
  std::string only;
};

// Smooth trajectories with ~2% missing samples in short gaps, a few filled ones, residuals.
Recording synthetic(std::size_t frames, std::size_t markers) {
  Recording r;
  r.rate_hz = 200.0;
  r.first_frame = 1;
  for (std::size_t m = 0; m < markers; ++m) {
    r.names.push_back("M" + std::to_string(m + 1));
  }
  r.resize(frames, markers);
  for (std::size_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / r.rate_hz;
    for (std::size_t m = 0; m < markers; ++m) {
      const std::size_t phase = (f + 37 * m) % 1000;
      if (phase < 20) {
        continue;  // a 20-frame gap every 5 s per marker
      }
      const double w = 0.5 + 0.01 * static_cast<double>(m);
      const Eigen::Vector3f p(static_cast<float>(500.0 * std::sin(w * t) + static_cast<double>(m)),
                              static_cast<float>(300.0 * std::cos(w * t)),
                              static_cast<float>(1000.0 + 10.0 * std::sin(3.0 * w * t)));
      const bool filled = phase < 25;
      r.set(f, m, p, filled ? SampleState::kFilled : SampleState::kMeasured,
            filled ? 0.0F : 0.4F + 0.001F * static_cast<float>(m));
      r.camera_mask[r.index(f, m)] = static_cast<std::uint8_t>(m % 127);
    }
  }
  return r;
}

std::size_t decoded_bytes(std::size_t frames, std::size_t markers) {
  // xyz (3 floats) + state + residual (float) + camera mask, per sample.
  return frames * markers *
         (3 * sizeof(float) + sizeof(SampleState) + sizeof(float) + sizeof(std::uint8_t));
}

struct Times {
  double wall_s = 1e30;
  double cpu_s = 1e30;
};

struct Result {
  Times best;
  long peak_rss_kb = 0;
  bool ok = false;
};

// Runs fn in a child; the child writes its best time to a pipe.
template <class Fn>
Result in_child(Fn fn) {
  int fd[2];
  if (pipe(fd) != 0) {
    std::perror("pipe");
    std::exit(1);
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Times best;
    int rc = 0;
    try {
      best = fn();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_io: %s\n", e.what());
      rc = 1;
    }
    if (write(fd[1], &best, sizeof best) != static_cast<ssize_t>(sizeof best)) {
      rc = 1;
    }
    _exit(rc);
  }
  close(fd[1]);
  Result res;
  Times best;
  const bool got = read(fd[0], &best, sizeof best) == static_cast<ssize_t>(sizeof best);
  close(fd[0]);
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  res.ok = got && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  res.best = best;
  res.peak_rss_kb = ru.ru_maxrss;
  return res;
}

double cpu_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Times one run of op and keeps the best wall and CPU time seen.
template <class Op>
void time_into(Times& best, Op op) {
  const double c0 = cpu_now_s();
  const auto t0 = std::chrono::steady_clock::now();
  op();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  best.wall_s = std::min(best.wall_s, wall);
  best.cpu_s = std::min(best.cpu_s, cpu_now_s() - c0);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const std::string v = argv[i + 1];
    if (k == "--frames") {
      o.frames = std::stoul(v);
    } else if (k == "--markers") {
      o.markers = std::stoul(v);
    } else if (k == "--reps") {
      o.reps = std::max(1, std::stoi(v));
    } else if (k == "--dir") {
      o.dir = v;
    } else if (k == "--format") {
      o.only = v;
    } else {
      std::fprintf(stderr, "bench_io: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const double decoded_mb = static_cast<double>(decoded_bytes(o.frames, o.markers)) / 1e6;
  std::printf(
      "synthetic recording: %zu frames x %zu markers at 200 Hz, decoded %.1f MB "
      "(18 bytes/sample); best of %d, warm page cache\n\n",
      o.frames, o.markers, decoded_mb, o.reps);
  std::printf(
      "| format | op | wall s | CPU s | frames/s (CPU) | MB/s (file, CPU) | file MB | "
      "peak RSS MB | peak / decoded |\n|---|---|---|---|---|---|---|---|---|\n");
  int failures = 0;
  for (const Format& fmt : kFormats) {
    if (!o.only.empty() && o.only != fmt.name) {
      continue;
    }
    const std::string path = o.dir + "/bench_io" + fmt.extension;
    const Result w = in_child([&] {
      const Recording r = synthetic(o.frames, o.markers);
      Times best;
      for (int k = 0; k < o.reps; ++k) {
        time_into(best, [&] { fmt.write(r, path); });
      }
      return best;
    });
    const Result rd = in_child([&] {
      Times best;
      for (int k = 0; k < o.reps; ++k) {
        // The recording is destroyed inside op (one alive at a time), so its release is timed.
        time_into(best, [&] {
          const Recording r = fmt.read(path);
          if (r.frame_count() != o.frames || r.marker_count() != o.markers) {
            throw host_sim::Error(path + ": read back a different size");
          }
        });
      }
      return best;
    });
    std::error_code ec;
    const double file_mb = static_cast<double>(std::filesystem::file_size(path, ec)) / 1e6;
    for (const auto& [op, res] : {std::pair<const char*, Result>{"write", w}, {"read", rd}}) {
      if (!res.ok) {
        std::printf("| %s | %s | failed | | | | | | |\n", fmt.name, op);
        ++failures;
        continue;
      }
      const double rss_mb = static_cast<double>(res.peak_rss_kb) * 1024.0 / 1e6;
      const double cpu = res.best.cpu_s;
      std::printf("| %s | %s | %.3f | %.3f | %.0f | %.0f | %.1f | %.1f | %.2f |\n", fmt.name, op,
                  res.best.wall_s, cpu, static_cast<double>(o.frames) / cpu, file_mb / cpu, file_mb,
                  rss_mb, rss_mb / decoded_mb);
    }
    std::filesystem::remove(path, ec);
  }
  return failures == 0 ? 0 : 1;
}
