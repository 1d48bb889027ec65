#include "replay.h"

#include <string.h>

#include "sitl.h"

namespace replay {

namespace {

struct Reader {
    const uint8_t* p;
    size_t left;
    bool bad = false;
    const uint8_t* take(size_t n) {
        if (n > left) {
            bad = true;
            left = 0;
            return nullptr;
        }
        const uint8_t* at = p;
        p += n;
        left -= n;
        return at;
    }
    uint32_t u32() {
        const uint8_t* b = take(4);
        return b ? uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 |
                       uint32_t(b[3]) << 24
                 : 0;
    }
    uint16_t u16() {
        const uint8_t* b = take(2);
        return b ? static_cast<uint16_t>(b[0] | b[1] << 8) : 0;
    }
};

Result fail(Result r, const char* why) {
    r.ok = false;
    r.error = why;
    return r;
}

}  // namespace

Result play(const uint8_t* trace, size_t n, Meter& meter, Crc32 crc32) {
    Result r{};
    Reader in{trace, n};
    const uint8_t* magic = in.take(4);
    if (!magic || memcmp(magic, "ADAT", 4) != 0) return fail(r, "not a trace (magic)");
    if (in.u32() != VERSION) return fail(r, "trace version");
    if (in.u32() != sizeof(SitlConfig)) return fail(r, "SitlConfig size differs");
    SitlConfig cfg;
    const uint8_t* raw = in.take(sizeof cfg);
    if (!raw) return fail(r, "short trace");
    memcpy(&cfg, raw, sizeof cfg);
    static SitlIo io;
    memset(&io, 0, sizeof io);
    void* h = sitl_new(&cfg, &io);
    if (!h) return fail(r, "sitl_new failed");
    sitl_boot(h);
    static uint8_t out[4096];  // a read takes at most one loop's wire bytes (288)
    for (;;) {
        const uint8_t* op = in.take(1);
        if (!op) {
            sitl_free(h);
            return fail(r, "trace ends without 'Z'");
        }
        switch (*op) {
            case 'W': {
                const uint16_t k = in.u16();
                const uint8_t* b = in.take(k);
                if (!b) break;
                meter.start();
                sitl_write(h, b, k);
                meter.stop();
                break;
            }
            case 'S':
                io.d1 = in.u32();
                io.d2 = in.u32();
                meter.start();
                sitl_step(h);
                meter.stop();
                break;
            case 'R': {
                const uint16_t k = in.u16();
                if (k > sizeof out) {
                    sitl_free(h);
                    return fail(r, "a read larger than the player's buffer");
                }
                meter.start();
                const int got = sitl_read(h, out, k);
                meter.stop();
                r.bytes_out += static_cast<uint32_t>(got);
                r.crc_out = crc32(r.crc_out, out, static_cast<uint32_t>(got));
                break;
            }
            case 'E':
                meter.period_end(r.periods++, io.state);
                break;
            case 'Z':
                r.want_loops = in.u32();
                r.want_bytes = in.u32();
                r.want_crc = in.u32();
                r.want_state = static_cast<int32_t>(in.u32());
                r.loops = io.loops;
                r.state = io.state;
                sitl_free(h);
                if (in.bad) return fail(r, "short trace");
                if (r.loops != r.want_loops || r.bytes_out != r.want_bytes ||
                    r.crc_out != r.want_crc || r.state != r.want_state)
                    return fail(r, "the firmware did not end as recorded");
                r.ok = true;
                return r;
            default:
                sitl_free(h);
                return fail(r, "unknown event in trace");
        }
        if (in.bad) {
            sitl_free(h);
            return fail(r, "short trace");
        }
    }
}

}  // namespace replay
