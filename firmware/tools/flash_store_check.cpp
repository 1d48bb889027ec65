// Host check of firmware/teensy/flash_store: a simulated NOR flash (erase sets 0xFF,
// programming only clears bits, a word may be programmed once) loses power after every
// possible number of operations during a run of saves; at each cut the store must load
// the newest completed save or, if the cut hit a save, the one before it, never garbage.
// A cut in the middle of an operation leaves that word or sector half done (random bits).
// Prints "N passed, M failed" and exits non-zero on any failure.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vector>

#include "flash_store.h"

namespace {

constexpr uint32_t SECTOR = 2048;
constexpr uint32_t BASE = 0x3F000;

struct Rng {
    uint64_t s;
    uint32_t next() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        return static_cast<uint32_t>(s);
    }
};

class SimFlash : public ada_teensy::FlashDevice {
public:
    std::vector<uint32_t> words = std::vector<uint32_t>(2 * SECTOR / 4, 0xFFFFFFFFu);
    long ops_left = -1;  // power is lost when this reaches 0 (-1: never)
    bool dead = false;
    bool violation = false;  // a word programmed twice with bits to set: a store bug
    Rng rng{12345};

    bool step() {
        if (dead) return false;
        if (ops_left == 0) {
            dead = true;
            return false;
        }
        if (ops_left > 0) --ops_left;
        return true;
    }
    uint32_t idx(uint32_t addr) const { return (addr - BASE) / 4; }
    bool erase_sector(uint32_t addr) override {
        bool ok = step();
        uint32_t first = idx(addr);
        for (uint32_t i = 0; i < SECTOR / 4; ++i) {
            // A cut erase sets some words and leaves others as they were.
            if (ok || (rng.next() & 1)) words[first + i] = 0xFFFFFFFFu;
        }
        return ok;
    }
    bool program_word(uint32_t addr, uint32_t value) override {
        if (dead) return false;
        uint32_t& w = words[idx(addr)];
        if ((~w & value) != 0) violation = true;  // would need to set a cleared bit
        if (!step()) {
            w &= value | rng.next();  // half programmed: some of the bits cleared
            return false;
        }
        w &= value;
        return true;
    }
    uint32_t read_word(uint32_t addr) const override { return words[idx(addr)]; }
};

std::vector<uint8_t> payload(int k) {
    // Lengths vary so records straddle the end of a sector at different places.
    size_t n = 40 + static_cast<size_t>((k * 37) % 300);
    std::vector<uint8_t> p(n);
    for (size_t i = 0; i < n; ++i) p[i] = static_cast<uint8_t>(k * 31 + i * 7);
    return p;
}

}  // namespace

int main() {
    constexpr int SAVES = 40;
    int passed = 0, failed = 0;
    // How many operations a full run takes, then a cut after each of them.
    SimFlash probe;
    {
        ada_teensy::FlashStore store(probe, BASE, SECTOR);
        probe.ops_left = 1L << 40;
        for (int k = 0; k < SAVES; ++k) store.save(payload(k).data(), payload(k).size());
    }
    const long total_ops = (1L << 40) - probe.ops_left;
    for (long cut = 0; cut <= total_ops; ++cut) {
        SimFlash flash;
        flash.rng.s = 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(cut);
        flash.ops_left = cut;
        int completed = -1;
        {
            ada_teensy::FlashStore store(flash, BASE, SECTOR);
            for (int k = 0; k < SAVES; ++k) {
                auto p = payload(k);
                if (!store.save(p.data(), p.size())) break;
                completed = k;
            }
        }
        // Power comes back: a fresh store over the same flash.
        flash.dead = false;
        flash.ops_left = -1;
        ada_teensy::FlashStore store(flash, BASE, SECTOR);
        uint8_t out[ada_teensy::FlashStore::MAX_PAYLOAD_BYTES];
        size_t n = store.load(out, sizeof out);
        bool ok = !flash.violation;
        auto matches = [&](int k) {
            if (k < 0) return n == 0;
            auto p = payload(k);
            return n == p.size() && memcmp(out, p.data(), n) == 0;
        };
        // The cut save (completed + 1) may or may not have finished its last word.
        ok = ok && (matches(completed) || matches(completed + 1));
        // And the store keeps working after the cut.
        auto q = payload(1000);
        ok = ok && store.save(q.data(), q.size()) && store.load(out, sizeof out) == q.size() &&
             memcmp(out, q.data(), q.size()) == 0 && !flash.violation;
        if (ok) {
            ++passed;
        } else {
            ++failed;
            if (failed < 5) fprintf(stderr, "cut after %ld ops: loaded %zu bytes, last save %d\n",
                                    cut, n, completed);
        }
    }
    // Wear: 40 saves of up to 340 bytes in two 2 KB sectors need few erases.
    SimFlash wear;
    ada_teensy::FlashStore store(wear, BASE, SECTOR);
    for (int k = 0; k < 1000; ++k) store.save(payload(3).data(), 64);
    printf("erases for 1000 saves of 64 bytes: %u\n", store.erase_count());
    if (store.erase_count() > 1000 / 20) ++failed; else ++passed;
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
