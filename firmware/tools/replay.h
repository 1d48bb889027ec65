// Plays a loop-cost trace into the SITL firmware (firmware/sitl/sitl.h): the calls a
// recorded session made (ada_ground/sitl/looptrace.py: bytes from the ground, the
// MS5803 counts of each loop, reads at the wire's rate), in the same order with the same
// arguments, so the firmware takes the same path again, on any build of it. The
// platform meters the firmware's calls and is told where each 40 Hz period ends.
//
// Trace (little-endian): "ADAT", u32 version, u32 sizeof(SitlConfig), the SitlConfig;
// then events: 'W' u16 n + n bytes (sitl_write), 'S' u32 d1 u32 d2 (sitl_step with
// those counts), 'R' u16 n (sitl_read of up to n bytes), 'E' (a period ends), and last
// 'Z' u32 loops u32 bytes u32 crc32 i32 state: what the recording ended with.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace replay {

constexpr uint32_t VERSION = 1;

class Meter {
public:
    virtual void start() = 0;  // a firmware call begins
    virtual void stop() = 0;   // and ends
    virtual void period_end(uint32_t period, int32_t state) = 0;

protected:
    ~Meter() = default;
};

using Crc32 = uint32_t (*)(uint32_t crc, const uint8_t* data, uint32_t n);

struct Result {
    bool ok;                // the trace was well formed and the firmware ended as recorded
    const char* error;      // why not (nullptr if ok)
    uint32_t periods, loops, bytes_out, crc_out;
    int32_t state;
    uint32_t want_loops, want_bytes, want_crc;
    int32_t want_state;
};

Result play(const uint8_t* trace, size_t n, Meter& meter, Crc32 crc32);

}  // namespace replay
