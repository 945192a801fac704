#include "arduino_shim.h"

#include <string.h>

HardwareSerial Serial;
TwoWire Wire;
EEPROMClass EEPROM;

namespace {

struct Device {
  uint8_t address;
  int channel;
  shim::I2cDevice* device;
};

struct State {
  uint64_t time_us = 0;
  shim::PinListener* listener = nullptr;
  uint8_t levels[32] = {};
  uint8_t modes[32] = {};
  uint64_t edges[32] = {};
  std::vector<Device> devices;
  bool mux_enabled = false;
  uint8_t mux_address = 0x70;
  uint8_t mux_mask = 0;
  std::deque<uint8_t> rx;
  std::deque<uint8_t> tx;
  uint32_t timer_hz = 0;
  void (*timer_isr)() = nullptr;
  std::vector<uint8_t> eeprom = std::vector<uint8_t>(1024, 0xFF);
};

State& state() {
  static State s;
  return s;
}

// The device answering at an address, given the multiplexer's channel mask.
shim::I2cDevice* find_device(uint8_t address) {
  State& s = state();
  for (const Device& d : s.devices) {
    if (d.address != address) continue;
    if (d.channel < 0 || (s.mux_enabled && (s.mux_mask & (1u << d.channel)))) return d.device;
  }
  return nullptr;
}

}  // namespace

uint32_t micros() { return static_cast<uint32_t>(state().time_us); }
uint32_t millis() { return static_cast<uint32_t>(state().time_us / 1000); }

void pinMode(uint8_t pin, uint8_t mode) {
  if (pin < 32) state().modes[pin] = mode;
}

void digitalWrite(uint8_t pin, uint8_t value) {
  State& s = state();
  if (pin >= 32) return;
  value = value ? HIGH : LOW;
  if (value == HIGH && s.levels[pin] == LOW) ++s.edges[pin];
  s.levels[pin] = value;
  if (s.listener != nullptr) s.listener->pin_changed(pin, value);
}

int digitalRead(uint8_t pin) { return pin < 32 ? state().levels[pin] : LOW; }
void delayMicroseconds(unsigned int) {}
void noInterrupts() {}
void interrupts() {}

void HardwareSerial::begin(unsigned long) {}

int HardwareSerial::available() { return static_cast<int>(state().rx.size()); }

int HardwareSerial::read() {
  State& s = state();
  if (s.rx.empty()) return -1;
  const uint8_t b = s.rx.front();
  s.rx.pop_front();
  return b;
}

size_t HardwareSerial::write(uint8_t byte) {
  state().tx.push_back(byte);
  return 1;
}

size_t HardwareSerial::write(const uint8_t* data, size_t n) {
  std::deque<uint8_t>& tx = state().tx;
  for (size_t i = 0; i < n; ++i) tx.push_back(data[i]);
  return n;
}

void TwoWire::beginTransmission(uint8_t address) {
  address_ = address;
  tx_.clear();
}

size_t TwoWire::write(uint8_t byte) {
  tx_.push_back(byte);
  return 1;
}

uint8_t TwoWire::endTransmission(bool) {
  State& s = state();
  if (s.mux_enabled && address_ == s.mux_address) {
    if (!tx_.empty()) s.mux_mask = tx_.back();
    return 0;
  }
  shim::I2cDevice* device = find_device(address_);
  if (device == nullptr) return 2;
  return device->i2c_write(tx_.data(), tx_.size()) ? 0 : 2;
}

uint8_t TwoWire::requestFrom(uint8_t address, uint8_t n) {
  State& s = state();
  rx_.clear();
  if (s.mux_enabled && address == s.mux_address) {
    for (uint8_t i = 0; i < n; ++i) rx_.push_back(s.mux_mask);
    return n;
  }
  shim::I2cDevice* device = find_device(address);
  std::vector<uint8_t> buf(n, 0);
  if (device == nullptr || !device->i2c_read(buf.data(), n)) return 0;
  for (uint8_t b : buf) rx_.push_back(b);
  return n;
}

int TwoWire::available() { return static_cast<int>(rx_.size()); }

int TwoWire::read() {
  if (rx_.empty()) return -1;
  const uint8_t b = rx_.front();
  rx_.pop_front();
  return b;
}

uint8_t EEPROMClass::read(int address) {
  std::vector<uint8_t>& e = state().eeprom;
  return (address >= 0 && static_cast<size_t>(address) < e.size()) ? e[address] : 0xFF;
}

void EEPROMClass::write(int address, uint8_t value) {
  std::vector<uint8_t>& e = state().eeprom;
  if (address >= 0 && static_cast<size_t>(address) < e.size()) e[address] = value;
}

namespace shim {

void set_time_us(uint64_t firmware_us) { state().time_us = firmware_us; }
void set_pin_listener(PinListener* listener) { state().listener = listener; }
uint8_t pin_level(uint8_t pin) { return pin < 32 ? state().levels[pin] : LOW; }
uint8_t pin_mode(uint8_t pin) { return pin < 32 ? state().modes[pin] : INPUT; }
uint64_t rising_edges(uint8_t pin) { return pin < 32 ? state().edges[pin] : 0; }

void attach_i2c(uint8_t address, I2cDevice* device, int channel) {
  state().devices.push_back(Device{address, channel, device});
}

void enable_mux(uint8_t mux_address) {
  state().mux_enabled = true;
  state().mux_address = mux_address;
}

void clear_i2c() {
  state().devices.clear();
  state().mux_enabled = false;
  state().mux_mask = 0;
}

bool serial_rx_push(uint8_t byte) {
  State& s = state();
  if (s.rx.size() >= kSerialRxCapacity) return false;
  s.rx.push_back(byte);
  return true;
}

size_t serial_rx_size() { return state().rx.size(); }
std::deque<uint8_t>& serial_tx() { return state().tx; }

void start_timer(uint32_t hz, void (*isr)()) {
  state().timer_hz = hz;
  state().timer_isr = isr;
}

uint32_t timer_hz() { return state().timer_hz; }

void run_timer_isr() {
  if (state().timer_isr != nullptr) state().timer_isr();
}

std::vector<uint8_t>& eeprom() { return state().eeprom; }

void reset_mcu() {
  State& s = state();
  // Pins float as inputs after a reset; tell the listener the outputs went low.
  for (uint8_t pin = 0; pin < 32; ++pin) {
    if (s.modes[pin] == OUTPUT && s.levels[pin] != LOW && s.listener != nullptr) {
      s.listener->pin_changed(pin, LOW);
    }
    s.levels[pin] = LOW;
    s.modes[pin] = INPUT;
  }
  s.rx.clear();
  s.tx.clear();
  s.timer_hz = 0;
  s.timer_isr = nullptr;
  s.time_us = 0;
}

}  // namespace shim
