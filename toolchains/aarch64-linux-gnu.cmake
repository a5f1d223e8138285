# Cross build for Raspberry Pi 4 (Cortex-A72) and Pi 5 (Cortex-A76), 64-bit Raspberry Pi OS / Debian.
# Needs: crossbuild-essential-arm64, qemu-user-static, libgpiod-dev:arm64, libsystemd-dev:arm64,
# pkgconf:arm64 (scripts/install-deps --cross). CTest runs the arm64 binaries under qemu.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# armv8-a + CRC is what both the A72 and the A76 execute; tune for the A72 (the slower Pi 4).
# -ffp-contract=off: GCC fuses a*b+c into FMA on aarch64 (x86-64 has no FMA at the baseline), so
# the box and the host simulator would round differently and threshold decisions (clusters,
# gates) could differ. The simulator must predict what the box does, so no contraction.
set(CMAKE_CXX_FLAGS_INIT "-march=armv8-a+crc -mtune=cortex-a72 -ffp-contract=off")
set(CMAKE_C_FLAGS_INIT "-march=armv8-a+crc -mtune=cortex-a72 -ffp-contract=off")

set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
# Eigen and Catch2 are header-only and architecture-independent: their CMake packages live on the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# Debian's multiarch pkg-config wrapper answers with the arm64 .pc files.
set(PKG_CONFIG_EXECUTABLE /usr/bin/aarch64-linux-gnu-pkg-config CACHE FILEPATH "arm64 pkg-config")

# Tests run under qemu-user on the host's Debian arm64 multiarch runtime (libc6:arm64 and
# libstdc++6:arm64, scripts/install-deps --cross): the loader /lib/ld-linux-aarch64.so.1 and
# libc.so.6 then come from one glibc build, as on the Pi. Not -L /usr/aarch64-linux-gnu: that
# prefix supplies only the loader (libc6-arm64-cross 2.36-8cross1) while qemu falls back to host
# paths and the host's /etc/ld.so.cache for the libraries, so libc.so.6 came from libc6:arm64
# (2.36-9+deb12uN). ld.so and libc.so.6 of different builds disagree on the private layout of
# _rtld_global (4512 vs 4520 bytes) and the first pthread_create looped forever walking
# GL(dl_stack_cache) at the wrong offset: every test that starts a thread hung before the thread
# existed. "-L /" also turns qemu's path prefixing off.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L /)
if(NOT EXISTS /lib/ld-linux-aarch64.so.1)
  message(WARNING "/lib/ld-linux-aarch64.so.1 is missing: the arm64 tests cannot run under qemu "
                  "(install libc6:arm64 and libstdc++6:arm64: scripts/install-deps --cross)")
endif()
