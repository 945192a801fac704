// A simulated stepper + belt axis and the AS5600 that watches its shaft, for the emulator.
//
// Each STEP pulse turns the shaft by one microstep (when the driver is enabled) unless the
// step is lost: at the end stops (the carriage cannot leave [min_um, max_um]) or to an
// injected stall (the load is too high above some height, so upward steps are lost). The
// magnet sits on the shaft: the AS5600 reads the shaft angle (plus a mounting offset and
// optional noise) as a 12-bit value, and can be made to stop answering (a lost encoder).
#pragma once

#include <stdint.h>

#include "arduino_shim.h"

namespace sim {

struct Mechanics {
  int32_t steps_per_rev = 1600;  // microsteps per shaft revolution
  double um_per_rev = 40000.0;   // carriage travel per revolution (true, not calibrated)
  bool dir_high_is_up = true;    // the DIR pin level that moves the carriage up
  int encoder_dir = 1;           // +1: the magnet angle grows when the carriage goes up
  double min_um = 0.0;           // bottom end stop
  double max_um = 410000.0;      // top end stop
};

class Motor {
 public:
  void configure(const Mechanics& mechanics, double start_um);
  void set_direction_pin(bool high) { dir_high_ = high; }
  void set_enabled(bool enabled) { enabled_ = enabled; }
  void step_pulse();
  // Upward steps above from_um are lost (from_um <= min_um: all upward steps).
  void set_stall(bool on, double from_um);

  double position_um() const;
  // Shaft angle in magnet counts (4096 per revolution), without wrapping.
  double shaft_counts() const;
  uint64_t steps_taken() const { return taken_; }
  uint64_t steps_lost() const { return lost_; }
  const Mechanics& mechanics() const { return mech_; }

 private:
  Mechanics mech_;
  int64_t microsteps_ = 0;  // shaft position relative to the bottom end stop
  bool dir_high_ = false;
  bool enabled_ = true;
  bool stall_ = false;
  double stall_from_um_ = 0.0;
  uint64_t taken_ = 0;
  uint64_t lost_ = 0;
};

class As5600Sim final : public shim::I2cDevice {
 public:
  void configure(const Motor* motor, uint16_t magnet_offset, int noise_counts, uint32_t seed);
  void set_responding(bool responding) { responding_ = responding; }
  void set_magnet_present(bool present) { magnet_ = present; }
  bool responding() const { return responding_; }
  uint16_t raw_angle();
  bool i2c_write(const uint8_t* data, size_t n) override;
  bool i2c_read(uint8_t* out, size_t n) override;

 private:
  uint8_t register_value(uint8_t reg);
  const Motor* motor_ = nullptr;
  uint16_t offset_ = 0;
  int noise_ = 0;
  uint32_t rng_ = 1;
  bool responding_ = true;
  bool magnet_ = true;
  uint8_t pointer_ = 0;
  uint16_t latched_ = 0;
};

}  // namespace sim
