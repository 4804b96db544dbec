# Cross-compiling for aarch64 (Jetson) with Debian's crossbuild-essential-arm64 and the
# arm64 multiarch -dev packages; the test binaries run under qemu-aarch64.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /usr/lib/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# ctest runs the cross-built tests through qemu. The binaries load the arm64 multiarch
# libraries (/lib/aarch64-linux-gnu, from the :arm64 packages). No `-L` sysroot: mixing the
# cross toolchain's libc with the multiarch one made threaded programs hang under qemu.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64)
