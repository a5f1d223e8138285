# Linux I/O HAL: UDP on loopback, serial over a pty pair, the loop on the real HAL with a
# malformed-input flood and the allocation harness, GPIO through a link-time fake of libgpiod,
# sd_notify through a Unix datagram socket.
gapless_add_test(test_linux_udp SOURCES test_udp.cpp LIBS hal_linux TIMEOUT 120)
gapless_add_test(test_linux_serial SOURCES test_serial_pty.cpp LIBS hal_linux TIMEOUT 120)
gapless_add_test(test_linux_io_loop SOURCES test_io_loop.cpp LIBS gaplessd_lib ALLOC TIMEOUT 300)
gapless_add_test(test_linux_sd_notify SOURCES test_sd_notify.cpp LIBS hal_linux hal_sim)

# The GPIO test compiles the real GpiodStatusOutput against libgpiod's header but links a fake of
# the libgpiod functions instead of the library (so it runs on any machine and records calls).
gapless_add_test(test_linux_gpio_fake
  SOURCES test_gpio_fake.cpp fake_gpiod.cpp ${PROJECT_SOURCE_DIR}/hal/linux/gpiod_status_output.cpp
  LIBS hal_api)
target_include_directories(test_linux_gpio_fake PRIVATE ${PROJECT_SOURCE_DIR}/hal/linux/include
  $<TARGET_PROPERTY:PkgConfig::GPIOD,INTERFACE_INCLUDE_DIRECTORIES>)
