// The host HAL and the C API of the SITL (see sitl.h).
#include "sitl.h"

#include <string.h>
#include <zlib.h>

#include <new>

#include "../core/firmware.h"

namespace {

constexpr int RX_CAP = 8192;

class SitlHal final : public ada::Hal {
 public:
  SitlIo *io = nullptr;
  uint64_t now_us = 0;
  int32_t pos = ada::facts::HOME_COUNT;  // the rack, in steps above the end switch
  bool up = true;
  uint8_t eeprom[ada::EEPROM_BYTES];
  uint8_t store[2][ada::STORE_SLOT_BYTES];
  uint16_t prom[8] = {};
  uint64_t uid = 0;
  bool reboot_flag = false;
  // serial
  uint8_t rx[RX_CAP];
  int rx_head = 0, rx_len = 0;
  uint8_t *tx = nullptr;
  int tx_cap = 512, tx_head = 0, tx_len = 0;
  // MS5803
  int spi_cmd = -1, spi_pos = 0;
  uint32_t adc = 0;

  SitlHal() {
    memset(eeprom, 0xFF, sizeof eeprom);
    memset(store, 0xFF, sizeof store);
  }

  uint32_t micros() override { return static_cast<uint32_t>(now_us); }
  uint64_t link_micros() override { return io->link_us ? io->link_us : now_us; }
  void delay_us(uint32_t) override {}

  void spi_select(bool on) override {
    if (on) {
      spi_cmd = -1;
      spi_pos = 0;
    }
  }
  uint8_t spi_transfer(uint8_t out) override {
    if (spi_cmd < 0) {  // the command byte
      spi_cmd = out;
      if ((out & 0xF0) == 0x40 || (out & 0xF0) == 0x50) {
        adc = io->fault_adc_zero ? 0 : ((out & 0xF0) == 0x40 ? io->d1 : io->d2);
        io->osr = 256 << ((out & 0x0F) / 2);
        ++io->conversions;
      }
      return 0;
    }
    const int i = spi_pos++;
    if (spi_cmd == 0x00) {  // ADC read: 24 bits, MSB first; 0 until the next conversion
      const uint8_t b = static_cast<uint8_t>(adc >> (16 - 8 * i));
      if (i == 2) adc = 0;
      return i < 3 ? b : 0;
    }
    if ((spi_cmd & 0xF1) == 0xA0) {  // PROM word
      const uint16_t w = prom[(spi_cmd >> 1) & 7];
      return i == 0 ? static_cast<uint8_t>(w >> 8) : (i == 1 ? static_cast<uint8_t>(w) : 0);
    }
    return 0;
  }

  void stepper_dir(bool u) override { up = u; }
  void stepper_pulse() override {
    if (up) pos = pos < ada::facts::MAX_COUNT ? pos + 1 : pos;  // the mechanical stop
    else pos = pos > 0 ? pos - 1 : 0;
  }
  void stepper_enable(bool) override {}
  bool end_switch() override { return !io->fault_end_switch && pos == 0; }

  void eeprom_read(uint16_t a, uint8_t *dst, uint16_t n) override {
    for (uint16_t i = 0; i < n; ++i) dst[i] = (a + i < ada::EEPROM_BYTES) ? eeprom[a + i] : 0xFF;
  }
  void eeprom_write(uint16_t a, const uint8_t *src, uint16_t n) override {
    for (uint16_t i = 0; i < n; ++i)
      if (a + i < ada::EEPROM_BYTES) eeprom[a + i] = src[i];
  }
  void store_read(uint8_t s, uint8_t *dst, uint16_t n) override {
    memcpy(dst, store[s & 1], n < ada::STORE_SLOT_BYTES ? n : ada::STORE_SLOT_BYTES);
  }
  bool store_write(uint8_t s, const uint8_t *src, uint16_t n) override {
    if (n > ada::STORE_SLOT_BYTES) return false;
    memset(store[s & 1], 0xFF, ada::STORE_SLOT_BYTES);
    memcpy(store[s & 1], src, n);
    ++io->store_saves;
    return true;
  }

  int serial_read(uint8_t *dst, int max) override {
    int n = 0;
    while (n < max && rx_len > 0) {
      dst[n++] = rx[rx_head];
      rx_head = (rx_head + 1) % RX_CAP;
      --rx_len;
    }
    return n;
  }
  int serial_write(const uint8_t *src, int n) override {
    int k = 0;
    while (k < n && tx_len < tx_cap) {
      tx[(tx_head + tx_len) % tx_cap] = src[k++];
      ++tx_len;
    }
    return k;
  }
  int serial_tx_free() override { return tx_cap - tx_len; }

  uint32_t crc32(uint32_t crc, const uint8_t *data, uint32_t n) override {
    return static_cast<uint32_t>(::crc32(crc, data, n));
  }
  uint64_t serial_number() override { return uid; }
  void reboot() override { reboot_flag = true; }
};

struct Sitl {
  SitlHal hal;
  ada::Firmware fw{hal};
  ada::FwConfig cfg;
  float factory[ada::facts::N_PARAMS];
  SitlIo *io = nullptr;

  void publish() {
    const ada::Telemetry &t = fw.telemetry();
    io->t_us = hal.now_us;
    io->state = fw.state();
    io->mode = fw.last_mode();
    io->count = fw.count();
    io->rack_pos = hal.pos;
    io->faults = fw.faults();
    io->p_pa = t.p_pa;
    io->temp_cdeg = t.temp_cdeg;
    io->sens_osr = fw.params().as_int(ada::facts::P_SENS_OSR);
    io->z_m = t.z_m;
    io->zdot_m_s = t.zdot_m_s;
    io->zddot_m_s2 = t.zddot_m_s2;
    io->z_d_m = t.z_d_m;
    io->sigma_m_s2 = t.sigma_m_s2;
    io->d_hat_n_s = t.d_hat_n_s;
    io->alpha_cmd_deg = t.alpha_cmd_deg;
    io->gamma_deg = t.gamma_deg;
    io->loops = fw.loops();
    io->frames_ok = fw.frames_ok;
    io->crc_errors = fw.crc_errors;
    io->bad_signatures = fw.bad_signatures;
    io->replies_dropped = fw.replies_dropped;
    io->signing = fw.signing() ? 1 : 0;
  }

  void boot() {
    hal.now_us = 0;
    hal.pos = ada::facts::HOME_COUNT;  // the simulator's power cycle: the rack at home
    fw.boot(cfg);
  }

  void service() {
    fw.service();
    if (hal.reboot_flag) {
      hal.reboot_flag = false;
      ++io->reboots;
      boot();
    }
  }
};

}  // namespace

extern "C" {

int sitl_abi(void) { return static_cast<int>(sizeof(SitlIo) * 1000 + sizeof(SitlConfig)); }

void *sitl_new(const SitlConfig *cfg, SitlIo *io) {
  Sitl *s = new (std::nothrow) Sitl();
  if (!s) return nullptr;
  s->io = io;
  s->hal.io = io;
  s->hal.uid = cfg->uid;
  s->hal.tx_cap = cfg->tx_buffer_bytes > 0 ? cfg->tx_buffer_bytes : 512;
  s->hal.tx = new (std::nothrow) uint8_t[s->hal.tx_cap];
  memcpy(s->hal.prom, cfg->prom, sizeof s->hal.prom);
  s->cfg.personality = cfg->personality == 1 ? ada::PERS_AFFL_2017 : ada::PERS_PAPER;
  memcpy(s->cfg.build, cfg->build, sizeof s->cfg.build);
  s->cfg.build[8] = '\0';
  s->cfg.uid = cfg->uid;
  if (cfg->n_factory == ada::facts::N_PARAMS) {
    memcpy(s->factory, cfg->factory, sizeof s->factory);
    s->cfg.factory = s->factory;
  }
  s->publish();
  return s;
}

void sitl_boot(void *p) {
  Sitl *s = static_cast<Sitl *>(p);
  s->boot();
  s->publish();
}

int sitl_command(void *p, int cmd, float param1, char *why) {
  Sitl *s = static_cast<Sitl *>(p);
  int after = 0;
  const int r = s->fw.command(static_cast<uint16_t>(cmd), param1, why, &after);
  s->service();
  s->publish();
  return r;
}

void sitl_params(void *p, float *out) {
  const ada::Params &pr = static_cast<Sitl *>(p)->fw.params();
  for (int i = 0; i < ada::facts::N_PARAMS; ++i) out[i] = pr[i];
}

int sitl_n_params(void) { return ada::facts::N_PARAMS; }

void sitl_free(void *p) {
  Sitl *s = static_cast<Sitl *>(p);
  if (!s) return;
  delete[] s->hal.tx;
  delete s;
}

void sitl_step(void *p) {
  Sitl *s = static_cast<Sitl *>(p);
  const uint64_t start = s->hal.now_us;
  const uint64_t end = start + ada::LOOP_US;
  s->io->rack_pos_start = s->hal.pos;
  s->fw.control_loop();
  s->fw.service();  // the link's work at the loop start, as a board's main loop would
  for (;;) {  // the loop's period: the step pulses (the link's bytes move between steps)
    const uint32_t due = s->fw.service_steps();
    if (s->hal.reboot_flag) break;
    if (!due) break;
    const uint64_t at = start + static_cast<uint32_t>(due - static_cast<uint32_t>(start));
    if (at >= end) break;
    s->hal.now_us = at > s->hal.now_us ? at : s->hal.now_us;
  }
  s->hal.now_us = end;
  s->service();
  s->publish();
}

int sitl_write(void *p, const uint8_t *data, int n) {
  Sitl *s = static_cast<Sitl *>(p);
  int k = 0;
  while (k < n) {
    while (k < n && s->hal.rx_len < RX_CAP) {
      s->hal.rx[(s->hal.rx_head + s->hal.rx_len) % RX_CAP] = data[k++];
      ++s->hal.rx_len;
    }
    s->service();  // parse what arrived before taking more
  }
  s->publish();
  return k;
}

int sitl_read(void *p, uint8_t *out, int max) {
  Sitl *s = static_cast<Sitl *>(p);
  int n = 0;
  for (;;) {
    while (n < max && s->hal.tx_len > 0) {
      out[n++] = s->hal.tx[s->hal.tx_head];
      s->hal.tx_head = (s->hal.tx_head + 1) % s->hal.tx_cap;
      --s->hal.tx_len;
    }
    if (n >= max) break;
    s->service();  // the firmware refills the UART buffer
    if (s->hal.tx_len == 0) break;
  }
  s->publish();
  return n;
}

void sitl_power_cycle(void *p) {
  Sitl *s = static_cast<Sitl *>(p);
  s->hal.tx_len = 0;
  s->hal.rx_len = 0;
  ++s->io->reboots;
  s->boot();
  s->publish();
}

int sitl_log(void *p, int log_id, uint8_t *out, int max) {
  Sitl *s = static_cast<Sitl *>(p);
  const uint32_t size = s->fw.logs().size(log_id);
  if (out && max > 0) s->fw.logs().read(log_id, 0, out, size < static_cast<uint32_t>(max) ? size : max);
  return static_cast<int>(size);
}

void sitl_eeprom(void *p, uint8_t *out) { memcpy(out, static_cast<Sitl *>(p)->hal.eeprom, ada::EEPROM_BYTES); }

void sitl_eeprom_load(void *p, const uint8_t *in) {
  memcpy(static_cast<Sitl *>(p)->hal.eeprom, in, ada::EEPROM_BYTES);
}

void sitl_store(void *p, uint8_t *out) { memcpy(out, static_cast<Sitl *>(p)->hal.store, sizeof(SitlHal::store)); }

void sitl_store_load(void *p, const uint8_t *in) {
  Sitl *s = static_cast<Sitl *>(p);
  memcpy(s->hal.store, in, sizeof(SitlHal::store));
}

}  // extern "C"
