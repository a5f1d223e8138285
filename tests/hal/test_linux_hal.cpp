#include <catch2/catch.hpp>
#include <cstdlib>
#include <string>

#include "hal/linux/gpiod_status_output.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/sd_notify_watchdog.hpp"

TEST_CASE("monotonic clock is monotonic and sleeps to absolute deadlines") {
  hal::linux::MonotonicClock c;
  const std::uint64_t t0 = c.now_us();
  CHECK(c.sleep_until(t0 + 2000) == core::Status::kOk);
  const std::uint64_t t1 = c.now_us();
  CHECK(t1 >= t0 + 2000);
  CHECK(c.sleep_until(t0) == core::Status::kOk);  // past deadline: returns at once
  CHECK(c.now_us() >= t1);
}

TEST_CASE("sd_notify watchdog is a no-op outside systemd") {
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  hal::linux::MonotonicClock c;
  hal::linux::SdNotifyWatchdog w(c);
  CHECK(w.watchdog_period_us() == 0);
  CHECK(w.ready() == core::Status::kOk);
  CHECK(w.kick() == core::Status::kOk);
  CHECK(w.status("test") == core::Status::kOk);
}

TEST_CASE("gpio output without configured lines does nothing; a bad chip is named") {
  hal::linux::GpiodStatusOutput g;
  hal::linux::GpioConfig cfg;
  std::string err;
  CHECK(g.open(cfg, err) == core::Status::kOk);
  CHECK(g.show(hal::StatusLevels{true, true, true, true}) == core::Status::kOk);
  cfg.chip = "no-such-gpio-chip";
  cfg.heartbeat.enabled = true;
  CHECK(g.open(cfg, err) != core::Status::kOk);
  CHECK(err.find("no-such-gpio-chip") != std::string::npos);
}
