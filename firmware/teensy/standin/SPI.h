// STAND-IN, NOT TEENSYDUINO: declarations only of Teensyduino's SPI library as ADA's HAL
// uses it (see standin/Arduino.h).
#pragma once
#include <stdint.h>

constexpr uint8_t MSBFIRST = 1;
constexpr uint8_t SPI_MODE0 = 0x00;

class SPISettings {
public:
    SPISettings(uint32_t clock, uint8_t bitOrder, uint8_t dataMode);
private:
    uint32_t ctar_;
};

class SPIClass {
public:
    void begin();
    void beginTransaction(SPISettings settings);
    uint8_t transfer(uint8_t data);
    void endTransaction();
};
extern SPIClass SPI;
