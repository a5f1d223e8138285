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

set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L /usr/aarch64-linux-gnu)
