// AS5600 12-bit magnetic angle sensor over an abstract I2C bus, with multi-turn unwrapping.
//
// The sensor reports the magnet angle as RAW ANGLE (registers 0x0C high nibble, 0x0D low
// byte), 4096 counts per revolution. It is absolute within one revolution only: the driver
// counts revolutions by unwrapping successive readings (a jump of more than half a turn
// between two readings is taken as a wrap through 4095 <-> 0), so it must be read at least
// twice per half revolution of the motor. Plain C++: compiles on the Uno and the host.
#pragma once

#include <stdint.h>

namespace mg {

// The few I2C operations the firmware needs. Implementations: Wire on the Uno, the
// simulated bus on the host, fakes in the unit test.
class I2cBus {
 public:
  // Write the register address, then read n bytes (repeated start). False on a NACK/timeout.
  virtual bool read_registers(uint8_t address, uint8_t reg, uint8_t* out, uint8_t n) = 0;
  // Write one byte (no register address). False on a NACK/timeout.
  virtual bool write_byte(uint8_t address, uint8_t value) = 0;

 protected:
  ~I2cBus() = default;
};

// One downstream channel of a TCA9548A I2C multiplexer: several AS5600 share the fixed
// address 0x36, so boards with more than one axis put each sensor behind its own channel.
class MuxChannel final : public I2cBus {
 public:
  static constexpr uint8_t kDefaultAddress = 0x70;
  MuxChannel() = default;
  MuxChannel(I2cBus* parent, uint8_t channel, uint8_t mux_address = kDefaultAddress)
      : parent_(parent), channel_(channel), mux_address_(mux_address) {}
  bool read_registers(uint8_t address, uint8_t reg, uint8_t* out, uint8_t n) override;
  bool write_byte(uint8_t address, uint8_t value) override;

 private:
  bool select();
  I2cBus* parent_ = nullptr;
  uint8_t channel_ = 0;
  uint8_t mux_address_ = kDefaultAddress;
};

// Signed difference now - previous of two 12-bit angles, taking the shorter way round:
// in [-2048, 2047]. wrap_delta(4095, 0) == 1, wrap_delta(0, 4095) == -1.
int16_t wrap_delta(uint16_t previous, uint16_t now);

class As5600 {
 public:
  static constexpr uint8_t kAddress = 0x36;
  static constexpr uint8_t kRegStatus = 0x0B;
  static constexpr uint8_t kRegRawAngle = 0x0C;  // 0x0C (bits 11..8) and 0x0D (bits 7..0)
  static constexpr uint8_t kStatusMagnetDetected = 0x20;
  static constexpr uint8_t kStatusMagnetTooWeak = 0x10;
  static constexpr uint8_t kStatusMagnetTooStrong = 0x08;
  static constexpr int32_t kCountsPerRev = 4096;

  As5600() = default;
  explicit As5600(I2cBus* bus) : bus_(bus) {}
  void attach(I2cBus* bus) { bus_ = bus; }

  // Reads the first angle and starts counting from it (counts() == raw angle). False if
  // the sensor does not answer; call again later.
  bool begin();
  // Reads the raw angle and unwraps it into counts(). False (counts unchanged) on an
  // I2C failure.
  bool update();
  // Feeds one raw reading into the unwrapping (what update() does after the bus read).
  void feed(uint16_t raw);
  // Reads the STATUS register into ok (magnet detected, MD bit). False on an I2C failure.
  bool magnet_ok(bool& ok);

  bool started() const { return started_; }
  uint16_t raw() const { return raw_; }
  // Multi-turn angle: 4096 per revolution, continuous across the 4095 -> 0 wrap.
  int32_t counts() const { return counts_; }

 private:
  I2cBus* bus_ = nullptr;
  bool started_ = false;
  uint16_t raw_ = 0;
  int32_t counts_ = 0;
};

}  // namespace mg
