#include "ftfl_flash.h"

namespace ada_teensy {

namespace {

// FTFL registers (K20 RM, FTFL memory map). FCCOB0..3 lie in one 32-bit word at
// 0x40020004 as FCCOB0 << 24 | FCCOB1..3 (the 24-bit flash address), FCCOB4..7 in the
// word at 0x40020008; a little-endian word written there is programmed byte 0 first.
volatile uint8_t* const FTFL_FSTAT = reinterpret_cast<volatile uint8_t*>(0x40020000u);
volatile uint32_t* const FTFL_FCCOB_CMD = reinterpret_cast<volatile uint32_t*>(0x40020004u);
volatile uint32_t* const FTFL_FCCOB_DATA = reinterpret_cast<volatile uint32_t*>(0x40020008u);
volatile uint32_t* const FMC_PFB0CR = reinterpret_cast<volatile uint32_t*>(0x4001F004u);
constexpr uint8_t FSTAT_CCIF = 0x80;
constexpr uint8_t FSTAT_ACCERR = 0x20;
constexpr uint8_t FSTAT_FPVIOL = 0x10;
constexpr uint8_t FSTAT_MGSTAT0 = 0x01;
constexpr uint32_t FMC_CINV_WAY = 0xFu << 20;
constexpr uint32_t CMD_PROGRAM_LONGWORD = 0x06;
constexpr uint32_t CMD_ERASE_SECTOR = 0x09;

// Launches the command loaded in FCCOB and waits for it, all from RAM: no instruction
// fetch and no literal load from flash may happen until CCIF is set again.
__attribute__((section(".fastrun"), noinline, noclone)) uint8_t ftfl_launch_from_ram() {
    *FTFL_FSTAT = FSTAT_CCIF;
    while ((*FTFL_FSTAT & FSTAT_CCIF) == 0) {
    }
    *FMC_PFB0CR |= FMC_CINV_WAY;
    return *FTFL_FSTAT;
}

bool run(uint32_t cmd_word, const uint32_t* data) {
    uint32_t primask;
    asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
    while ((*FTFL_FSTAT & FSTAT_CCIF) == 0) {
    }
    *FTFL_FSTAT = FSTAT_ACCERR | FSTAT_FPVIOL;  // clear the error flags of a former command
    *FTFL_FCCOB_CMD = cmd_word;
    if (data != nullptr) *FTFL_FCCOB_DATA = *data;
    uint8_t status = ftfl_launch_from_ram();
    asm volatile("msr primask, %0" ::"r"(primask) : "memory");
    return (status & (FSTAT_ACCERR | FSTAT_FPVIOL | FSTAT_MGSTAT0)) == 0;
}

bool in_store(uint32_t addr) {
    return addr >= FLASH_STORE_ADDR && addr < FLASH_STORE_ADDR + FLASH_STORE_BYTES;
}

}  // namespace

bool FtflFlash::erase_sector(uint32_t addr) {
    if (!in_store(addr) || addr % FLASH_SECTOR_BYTES != 0) return false;
    return run((CMD_ERASE_SECTOR << 24) | addr, nullptr);
}

bool FtflFlash::program_word(uint32_t addr, uint32_t value) {
    if (!in_store(addr) || addr % 4 != 0) return false;
    return run((CMD_PROGRAM_LONGWORD << 24) | addr, &value);
}

uint32_t FtflFlash::read_word(uint32_t addr) const {
    if (!in_store(addr) || addr % 4 != 0) return 0xFFFFFFFFu;
    return *reinterpret_cast<const volatile uint32_t*>(static_cast<uintptr_t>(addr));
}

}  // namespace ada_teensy
