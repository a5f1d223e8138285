// GpiodStatusOutput against a link-time fake of libgpiod (this binary does not link libgpiod):
// lines requested dark, active-low applied by the kernel flag, a write only when a level
// changes, lookup by label, errors naming the line, everything released on close/destruction.
#include <gpiod.h>

#include <catch2/catch.hpp>

#include "fake_gpiod.hpp"
#include "hal/linux/gpiod_status_output.hpp"

using core::Status;

namespace {
hal::linux::GpioConfig config(const char* chip) {
  hal::linux::GpioConfig c;
  c.chip = chip;
  c.heartbeat = {true, 17, false};
  c.tracking = {true, 27, true};  // active-low LED
  c.fault = {true, 22, false};
  c.frame_pulse = {false, 23, false};
  return c;
}
}  // namespace

TEST_CASE("gpio: lines requested dark, active-low on the pin, writes only on change") {
  fake_gpiod::state() = {};
  auto& st = fake_gpiod::state();
  {
    hal::linux::GpiodStatusOutput g;
    std::string err;
    REQUIRE(g.open(config("gpiochip0"), err) == Status::kOk);
    CHECK(st.lines[17].requested);
    CHECK(st.lines[27].requested);
    CHECK(st.lines[27].active_low);
    CHECK_FALSE(st.lines[17].active_low);
    CHECK_FALSE(st.lines[23].requested);  // disabled
    CHECK(st.lines[17].consumer == "gaplessd");
    // Dark at start: active-high pin low, active-low pin high.
    CHECK(st.lines[17].physical == 0);
    CHECK(st.lines[27].physical == 1);

    hal::StatusLevels lv;
    lv.tracking = true;
    REQUIRE(g.show(lv) == Status::kOk);
    CHECK(st.lines[27].physical == 0);  // lit active-low LED = pin low
    CHECK(st.lines[27].writes == 1);
    CHECK(st.lines[17].writes == 0);  // heartbeat unchanged (dark): no write
    for (int i = 0; i < 10; ++i) {
      REQUIRE(g.show(lv) == Status::kOk);  // same levels: no syscalls
    }
    CHECK(st.lines[27].writes == 1);
    CHECK(st.lines[17].writes == 0);
    lv.heartbeat = true;
    lv.fault = true;
    lv.frame_pulse = true;  // line not enabled: ignored
    REQUIRE(g.show(lv) == Status::kOk);
    CHECK(st.lines[17].physical == 1);
    CHECK(st.lines[22].physical == 1);
    CHECK(st.lines[17].writes == 1);
    CHECK(st.lines[23].writes == 0);
    lv.heartbeat = false;
    REQUIRE(g.show(lv) == Status::kOk);
    CHECK(st.lines[17].writes == 2);
    CHECK(st.lines[17].physical == 0);
    CHECK(st.lines[22].writes == 1);
  }  // destructor
  CHECK_FALSE(st.lines[17].requested);
  CHECK_FALSE(st.lines[27].requested);
  CHECK_FALSE(st.lines[22].requested);
  CHECK(st.lines[17].releases == 1);
  CHECK(st.chips_open == 0);
}

TEST_CASE("gpio: chip found by label; close releases; reopen works") {
  fake_gpiod::state() = {};
  auto& st = fake_gpiod::state();
  hal::linux::GpiodStatusOutput g;
  std::string err;
  REQUIRE(g.open(config("pinctrl-bcm2711"), err) == Status::kOk);
  CHECK(st.chips_open == 1);
  CHECK(st.lines[22].requested);
  g.close();
  CHECK_FALSE(st.lines[22].requested);
  CHECK(st.chips_open == 0);
  CHECK(g.show(hal::StatusLevels{true, true, true, true}) == Status::kOk);  // closed: nothing
  CHECK(st.lines[22].writes == 0);
  REQUIRE(g.open(config("gpiochip0"), err) == Status::kOk);
  CHECK(st.lines[22].requested);
}

TEST_CASE("gpio: a missing line or a busy line is named and nothing stays requested") {
  fake_gpiod::state() = {};
  auto& st = fake_gpiod::state();
  hal::linux::GpiodStatusOutput g;
  std::string err;
  auto c = config("gpiochip0");
  c.fault.offset = 99;
  CHECK(g.open(c, err) == Status::kInvalidArgument);
  CHECK(err.find("gpio.fault") != std::string::npos);
  CHECK(err.find("99") != std::string::npos);
  CHECK_FALSE(st.lines[17].requested);
  CHECK_FALSE(st.lines[27].requested);
  CHECK(st.chips_open == 0);

  c = config("gpiochip0");
  c.fault.offset = 17;  // same line as heartbeat: the second request is refused (EBUSY)
  CHECK(g.open(c, err) == Status::kIoError);
  CHECK(err.find("gpio.fault") != std::string::npos);
  CHECK_FALSE(st.lines[17].requested);
  CHECK(st.chips_open == 0);

  CHECK(g.open(config("no-such-chip"), err) == Status::kIoError);
  CHECK(err.find("no-such-chip") != std::string::npos);
}
