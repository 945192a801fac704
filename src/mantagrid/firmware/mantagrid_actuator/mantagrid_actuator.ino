// mantagrid actuator board: Arduino Uno + CNC shield V3 + A4988 drivers + AS5600 encoders.
//
// Thin glue only: pins, I2C (Wire), Serial at 115200 baud, the EEPROM identity and the
// 10 kHz step timer. Everything else is plain C++ in ../src (reached through the src
// symlink next to this file), shared with the host emulator. Protocol: ../PROTOCOL.md.
//
// One axis: the AS5600 sits directly on the I2C bus (A4 SDA, A5 SCL). Two or three axes:
// the sensors share address 0x36, so each sits behind channel <axis> of a TCA9548A
// multiplexer at 0x70.
#if defined(ARDUINO)
#include <Arduino.h>
#include <EEPROM.h>
#include <Wire.h>
#else
#include "arduino_shim.h"
#endif

#include "src/as5600.h"
#include "src/board.h"

namespace {

constexpr unsigned long kBaud = 115200;

// EEPROM layout: 'M' 'G' <layout 1> <axes> <id: 9 bytes, NUL-terminated> <watchdog ms, LE>.
constexpr int kEepromMagic0 = 0;
constexpr int kEepromLayout = 2;
constexpr int kEepromAxes = 3;
constexpr int kEepromId = 4;
constexpr int kEepromWatchdog = 13;

class WireBus final : public mg::I2cBus {
 public:
  bool read_registers(uint8_t address, uint8_t reg, uint8_t* out, uint8_t n) override {
    Wire.beginTransmission(address);
    Wire.write(reg);
    if (Wire.endTransmission(false) != 0) return false;
    if (Wire.requestFrom(address, n) != n) return false;
    for (uint8_t i = 0; i < n; ++i) out[i] = static_cast<uint8_t>(Wire.read());
    return true;
  }
  bool write_byte(uint8_t address, uint8_t value) override {
    Wire.beginTransmission(address);
    Wire.write(value);
    return Wire.endTransmission() == 0;
  }
};

class ShieldPins final : public mg::MotorPins {
 public:
  void set_direction(uint8_t axis, bool high) override {
    digitalWrite(mg::cnc_shield::kDirPin[axis], high ? HIGH : LOW);
  }
  void step(uint8_t axis) override {
    // digitalWrite takes about 4 us on the Uno: longer than the A4988's 1 us minimum pulse.
    digitalWrite(mg::cnc_shield::kStepPin[axis], HIGH);
    digitalWrite(mg::cnc_shield::kStepPin[axis], LOW);
  }
  void set_drivers_enabled(bool enabled) override {
    digitalWrite(mg::cnc_shield::kEnablePin, enabled ? LOW : HIGH);  // active low
  }
};

class SerialOut final : public mg::Output {
 public:
  void write(const char* data, uint8_t n) override {
    Serial.write(reinterpret_cast<const uint8_t*>(data), n);
  }
};

class EepromStore final : public mg::IdentityStore {
 public:
  bool save(const mg::Identity& identity) override {
    EEPROM.update(kEepromMagic0, 'M');
    EEPROM.update(kEepromMagic0 + 1, 'G');
    EEPROM.update(kEepromLayout, 1);
    EEPROM.update(kEepromAxes, identity.axes);
    for (int i = 0; i <= mg::kMaxIdLength; ++i) {
      EEPROM.update(kEepromId + i, static_cast<uint8_t>(identity.id[i]));
    }
    return true;
  }
};

WireBus g_wire;
mg::MuxChannel g_channels[mg::kMaxAxes];
mg::As5600 g_encoders[mg::kMaxAxes];
ShieldPins g_pins;
SerialOut g_out;
EepromStore g_store;
mg::Board g_board;

void load_identity(mg::Identity& identity, uint32_t& watchdog_ms) {
  identity = mg::Identity();
  watchdog_ms = mg::Watchdog::kDefaultTimeoutMs;
  if (EEPROM.read(kEepromMagic0) != 'M' || EEPROM.read(kEepromMagic0 + 1) != 'G' ||
      EEPROM.read(kEepromLayout) != 1) {
    return;  // never configured: board "A0" with one axis
  }
  mg::Identity stored;
  stored.axes = EEPROM.read(kEepromAxes);
  for (int i = 0; i <= mg::kMaxIdLength; ++i) {
    stored.id[i] = static_cast<char>(EEPROM.read(kEepromId + i));
  }
  stored.id[mg::kMaxIdLength] = '\0';
  if (stored.valid()) identity = stored;
  const uint32_t ms = static_cast<uint32_t>(EEPROM.read(kEepromWatchdog)) |
                      (static_cast<uint32_t>(EEPROM.read(kEepromWatchdog + 1)) << 8);
  if (ms >= mg::Watchdog::kMinTimeoutMs && ms != 0xFFFF) watchdog_ms = ms;
}

void step_isr() { g_board.step_isr(); }

#if defined(__AVR__)
void start_step_timer() {
  // Timer1, CTC mode, prescaler 8: 16 MHz / 8 / (199 + 1) = 10 kHz.
  noInterrupts();
  TCCR1A = 0;
  TCCR1B = _BV(WGM12) | _BV(CS11);
  TCNT1 = 0;
  OCR1A = F_CPU / 8 / mg::StepGenerator::kIsrHz - 1;
  TIMSK1 = _BV(OCIE1A);
  interrupts();
}
#else
void start_step_timer() { shim::start_timer(mg::StepGenerator::kIsrHz, step_isr); }
#endif

}  // namespace

#if defined(__AVR__)
ISR(TIMER1_COMPA_vect) { step_isr(); }
#endif

void setup() {
  Serial.begin(kBaud);
  Wire.begin();
  Wire.setClock(400000);
  Wire.setWireTimeout(3000, true);  // never hang the loop on a stuck bus
  for (uint8_t i = 0; i < mg::kMaxAxes; ++i) {
    pinMode(mg::cnc_shield::kStepPin[i], OUTPUT);
    pinMode(mg::cnc_shield::kDirPin[i], OUTPUT);
  }
  pinMode(mg::cnc_shield::kEnablePin, OUTPUT);
  digitalWrite(mg::cnc_shield::kEnablePin, HIGH);  // drivers off until the board starts

  mg::Identity identity;
  uint32_t watchdog_ms = 0;
  load_identity(identity, watchdog_ms);
  mg::As5600* encoders[mg::kMaxAxes];
  for (uint8_t i = 0; i < mg::kMaxAxes; ++i) {
    if (identity.axes == 1) {
      g_encoders[i].attach(&g_wire);
    } else {
      g_channels[i] = mg::MuxChannel(&g_wire, i);
      g_encoders[i].attach(&g_channels[i]);
    }
    encoders[i] = &g_encoders[i];
  }
  g_board.begin(identity, watchdog_ms, mg::AxisParams(), encoders, &g_pins, &g_out, &g_store,
                micros());
  start_step_timer();
}

void loop() {
  while (Serial.available() > 0) {
    g_board.feed(static_cast<uint8_t>(Serial.read()), micros());
  }
  g_board.tick(micros());
}
