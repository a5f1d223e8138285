// gaplessd's stats log line and STATUS text: wake-up lateness min, mean and p50 (bucket bound)
// from the loop snapshot next to the wire message's p99 bucket bound and max; the processing's
// CPU time and the overruns it explains.
#include <catch2/catch.hpp>
#include <cstring>
#include <string>

#include "firmware/stats_report.hpp"

TEST_CASE("stats line and status text show lateness min, mean, p50, p99 and max, and CPU time") {
  firmware::StatsSnapshot snap;
  for (int i = 0; i < 98; ++i) {
    snap.loop.wake_late_us.add(40);  // bucket [32, 64)
  }
  snap.loop.wake_late_us.add(5);
  snap.loop.wake_late_us.add(1000);  // bucket [512, 1024) -> p99 bound 1024
  const core::protocol::StatsMessage m = firmware::make_stats_message(snap, {}, 0, 2'000'000);
  const std::string with = firmware::format_stats_line(m, &snap.loop);
  INFO(with);
  // mean = (98 * 40 + 5 + 1000) / 100 = 49.25
  CHECK(with.find(" late_min=5us late_mean=49.2us late_p50<=64us late_p99<=1024us "
                  "late_max=1000us ") != std::string::npos);
  const std::string without = firmware::format_stats_line(m);
  CHECK(without.find("late_p50") == std::string::npos);
  CHECK(without.find("proc_cpu") == std::string::npos);
  CHECK(without.find(" late_p99<=1024us late_max=1000us ") != std::string::npos);

  // The processing's CPU time and the overruns it explains: only with the loop snapshot.
  firmware::StatsSnapshot busy;
  busy.loop.process_us.add(3000);
  busy.loop.process_cpu_us.add(90);  // bucket [64, 128)
  busy.loop.overruns = 4;
  busy.loop.overruns_cpu = 1;
  const core::protocol::StatsMessage mb = firmware::make_stats_message(busy, {}, 0, 1'000'000);
  const std::string cpu_line = firmware::format_stats_line(mb, &busy.loop);
  INFO(cpu_line);
  CHECK(cpu_line.find(" proc_max=3000us proc_cpu_p99<=128us proc_cpu_max=90us overruns_cpu=1 "
                      "overruns=4 ") != std::string::npos);

  char status[64];
  firmware::format_lateness_status(snap.loop, status, sizeof status);
  CHECK(std::string(status) == "late p50<=64us mean 49us max 1000us");
  char tiny[8];
  firmware::format_lateness_status(snap.loop, tiny, sizeof tiny);
  CHECK(std::strlen(tiny) == 7);  // truncated, terminated
}
