// The loop-cost replay on the host build (g++, the SITL library's own sources and
// flags): ``replay_host TRACE``. Run under ``valgrind --tool=callgrind
// --collect-atstart=no --toggle-collect=sitl_*`` it dumps the instructions of each
// 40 Hz period (callgrind counts only inside the firmware's calls); run alone it only
// checks that the firmware ends as the recording did. Prints one line:
//   REPLAY ok=<0|1> periods=N loops=N bytes=N crc=N state=N [error=...]
#include <stdio.h>
#include <stdlib.h>
#include <valgrind/callgrind.h>
#include <zlib.h>

#include <vector>

#include "replay.h"

namespace {

class CallgrindMeter final : public replay::Meter {
public:
    void start() override {}
    void stop() override {}
    void period_end(uint32_t period, int32_t state) override {
        char name[48];
        snprintf(name, sizeof name, "period %u state %d", period, state);
        CALLGRIND_DUMP_STATS_AT(name);
    }
};

uint32_t crc(uint32_t c, const uint8_t* data, uint32_t n) {
    return static_cast<uint32_t>(::crc32(c, data, n));
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: replay_host TRACE\n");
        return 2;
    }
    FILE* f = fopen(argv[1], "rb");
    if (!f) {
        fprintf(stderr, "replay_host: cannot open %s\n", argv[1]);
        return 2;
    }
    std::vector<uint8_t> trace;
    uint8_t buf[65536];
    size_t got;
    while ((got = fread(buf, 1, sizeof buf, f)) > 0) trace.insert(trace.end(), buf, buf + got);
    fclose(f);
    CallgrindMeter meter;
    const replay::Result r = replay::play(trace.data(), trace.size(), meter, crc);
    printf("REPLAY ok=%d periods=%u loops=%u bytes=%u crc=%u state=%d", r.ok ? 1 : 0,
           r.periods, r.loops, r.bytes_out, r.crc_out, r.state);
    if (!r.ok) printf(" error=%s", r.error);
    printf("\n");
    return r.ok ? 0 : 1;
}
