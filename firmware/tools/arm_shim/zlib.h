// Stand-in for zlib's header in the emulated board's loop-cost replay: sitl.cpp takes
// crc32() from zlib on the host; on the board replay_qemu.cpp gives the ARM boards' own
// (firmware/teensy/crc32_sw.h, the same CRC-32).
#pragma once
extern "C" unsigned long crc32(unsigned long crc, const unsigned char* buf, unsigned int len);
