// The SITL's C API: the firmware core on the host, driven in lockstep by Python
// (ada_ground/sitl/agent.py through ctypes). One call per 40 Hz loop: the simulator puts
// the sensor's D1/D2 answers for the loop into the shared SitlIo, sitl_step() runs the
// loop and its 25 ms period (the step pulses move the simulated rack), and the outputs
// are read back from the same SitlIo. Serial bytes go both ways through buffers.
#pragma once

#include <stdint.h>

extern "C" {

struct SitlIo {
  // in: what the simulated hardware answers during the next sitl_step
  uint32_t d1, d2;              // MS5803 counts for this loop's D1 and D2 conversions
  int32_t fault_end_switch;     // 1: the end switch never closes (a broken wire)
  int32_t fault_adc_zero;       // 1: every ADC read answers 0 (a dead sensor)
  uint64_t link_us;             // the port's clock (0: none given, the agent clock is used)
  // out: updated by every call
  uint64_t t_us;                // agent clock (micros since power-on)
  int32_t state, mode, count, rack_pos, rack_pos_start, osr, faults;
  int32_t p_pa, temp_cdeg, sens_osr;
  float z_m, zdot_m_s, zddot_m_s2, z_d_m, sigma_m_s2, d_hat_n_s, alpha_cmd_deg, gamma_deg;
  uint32_t loops, store_saves, reboots, conversions;
  uint32_t frames_ok, crc_errors, bad_signatures, replies_dropped;
  int32_t signing;              // 1 once a key is installed
};

struct SitlConfig {
  int32_t personality;          // 0 paper, 1 ada-affl-2017
  char build[9];                // AUTOPILOT_VERSION build name
  uint64_t uid;
  int32_t n_factory;            // number of factory values (0: the table's defaults)
  float factory[64];
  uint16_t prom[8];             // the simulated sensor's PROM
  int32_t tx_buffer_bytes;      // the simulated UART's transmit buffer
};

void *sitl_new(const SitlConfig *cfg, SitlIo *io);  // powered off: sitl_boot() starts it
void sitl_boot(void *sitl);                          // power on (EEPROM and store kept)
void sitl_free(void *sitl);
void sitl_step(void *sitl);
int sitl_write(void *sitl, const uint8_t *data, int n);  // from the ground; returns bytes taken
int sitl_read(void *sitl, uint8_t *out, int max);        // to the ground
void sitl_power_cycle(void *sitl);
// a COMMAND_LONG without the link (tests): MAV_RESULT_*, `why` gets the refusal (51 bytes)
int sitl_command(void *sitl, int cmd, float param1, char *why);
void sitl_params(void *sitl, float *out);             // the N_PARAMS values the firmware holds
int sitl_n_params(void);
int sitl_log(void *sitl, int log_id, uint8_t *out, int max);  // served image; returns its size
void sitl_eeprom(void *sitl, uint8_t *out);              // the 2048 EEPROM bytes
void sitl_eeprom_load(void *sitl, const uint8_t *in);    // replace them (a torn write, a test)
void sitl_store(void *sitl, uint8_t *out);               // the persistent area (2 x 512 B)
void sitl_store_load(void *sitl, const uint8_t *in);
int sitl_abi(void);                                      // sizeof(SitlIo) * 1000 + sizeof(SitlConfig)
}
