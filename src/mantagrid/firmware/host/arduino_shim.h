// A minimal Arduino API on the host, so the firmware sketch and its sources run unchanged
// in the emulator: a clock driven by the simulation, pins whose writes are reported to a
// listener (step pulses), a byte-queue Serial, an EEPROM array, and a Wire-like I2C bus
// that talks to simulated devices (optionally behind a TCA9548A multiplexer).
#pragma once

#include <stddef.h>
#include <stdint.h>

#include <deque>
#include <vector>

#define HIGH 0x1
#define LOW 0x0
#define INPUT 0x0
#define OUTPUT 0x1
#define INPUT_PULLUP 0x2

// Provided by the sketch.
void setup();
void loop();

uint32_t micros();
uint32_t millis();
void pinMode(uint8_t pin, uint8_t mode);
void digitalWrite(uint8_t pin, uint8_t value);
int digitalRead(uint8_t pin);
void delayMicroseconds(unsigned int us);
void noInterrupts();
void interrupts();

class HardwareSerial {
 public:
  void begin(unsigned long baud);
  int available();
  int read();
  size_t write(uint8_t byte);
  size_t write(const uint8_t* data, size_t n);
  size_t write(const char* data, size_t n) {
    return write(reinterpret_cast<const uint8_t*>(data), n);
  }
  void flush() {}
  explicit operator bool() const { return true; }
};
extern HardwareSerial Serial;

class TwoWire {
 public:
  void begin() {}
  void setClock(uint32_t) {}
  void setWireTimeout(uint32_t = 25000, bool = false) {}
  void beginTransmission(uint8_t address);
  size_t write(uint8_t byte);
  // 0: success, 2: address NACK (the Arduino codes).
  uint8_t endTransmission(bool send_stop = true);
  uint8_t requestFrom(uint8_t address, uint8_t n);
  int available();
  int read();

 private:
  uint8_t address_ = 0;
  std::vector<uint8_t> tx_;
  std::deque<uint8_t> rx_;
};
extern TwoWire Wire;

class EEPROMClass {
 public:
  uint8_t read(int address);
  void write(int address, uint8_t value);
  void update(int address, uint8_t value) { write(address, value); }
  uint16_t length() const { return 1024; }
};
extern EEPROMClass EEPROM;

// The simulated world's side of the shim.
namespace shim {

class PinListener {
 public:
  virtual void pin_changed(uint8_t pin, uint8_t value) = 0;

 protected:
  ~PinListener() = default;
};

class I2cDevice {
 public:
  // A write transaction (the first byte is usually a register address). False: NACK.
  virtual bool i2c_write(const uint8_t* data, size_t n) = 0;
  // A read transaction of n bytes. False: NACK.
  virtual bool i2c_read(uint8_t* out, size_t n) = 0;

 protected:
  ~I2cDevice() = default;
};

// The firmware's clock: microseconds since its last reset.
void set_time_us(uint64_t firmware_us);
void set_pin_listener(PinListener* listener);
uint8_t pin_level(uint8_t pin);
uint8_t pin_mode(uint8_t pin);
uint64_t rising_edges(uint8_t pin);

// I2C: a device at an address, directly on the bus (channel -1) or behind channel 0..7 of
// the multiplexer at mux_address (which answers once enable_mux() was called).
void attach_i2c(uint8_t address, I2cDevice* device, int channel = -1);
void enable_mux(uint8_t mux_address = 0x70);
void clear_i2c();

// Serial: bytes for the firmware (bounded like the Uno's 64-byte buffer) and from it.
constexpr size_t kSerialRxCapacity = 64;
bool serial_rx_push(uint8_t byte);  // false: buffer full, the byte is lost (an overrun)
size_t serial_rx_size();
std::deque<uint8_t>& serial_tx();

// The step timer: the sketch asks for a periodic interrupt; the emulator calls it.
void start_timer(uint32_t hz, void (*isr)());
uint32_t timer_hz();
void run_timer_isr();

std::vector<uint8_t>& eeprom();

// A microcontroller reset: pins, serial buffers and the timer go back to power-on
// state. The clock, EEPROM and I2C devices (external hardware) are kept.
void reset_mcu();

}  // namespace shim
