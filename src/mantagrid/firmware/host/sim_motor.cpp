#include "sim_motor.h"

#include <math.h>

namespace sim {

void Motor::configure(const Mechanics& mechanics, double start_um) {
  mech_ = mechanics;
  if (start_um < mech_.min_um) start_um = mech_.min_um;
  if (start_um > mech_.max_um) start_um = mech_.max_um;
  microsteps_ = llround((start_um - mech_.min_um) / mech_.um_per_rev * mech_.steps_per_rev);
  taken_ = 0;
  lost_ = 0;
}

void Motor::set_stall(bool on, double from_um) {
  stall_ = on;
  stall_from_um_ = from_um;
}

double Motor::position_um() const {
  return mech_.min_um + static_cast<double>(microsteps_) * mech_.um_per_rev / mech_.steps_per_rev;
}

double Motor::shaft_counts() const {
  return static_cast<double>(microsteps_) * 4096.0 / mech_.steps_per_rev;
}

void Motor::step_pulse() {
  if (!enabled_) return;  // driver off: the STEP input is ignored
  const int up = (dir_high_ == mech_.dir_high_is_up) ? 1 : -1;
  const double step_um = mech_.um_per_rev / mech_.steps_per_rev;
  const double next = position_um() + up * step_um;
  const bool at_stop = next < mech_.min_um - 1e-9 || next > mech_.max_um + 1e-9;
  const bool stalled = stall_ && up > 0 && position_um() >= stall_from_um_ - 1e-9;
  if (at_stop || stalled) {
    ++lost_;
    return;
  }
  microsteps_ += up;
  ++taken_;
}

void As5600Sim::configure(const Motor* motor, uint16_t magnet_offset, int noise_counts,
                          uint32_t seed) {
  motor_ = motor;
  offset_ = magnet_offset & 0x0FFF;
  noise_ = noise_counts;
  rng_ = seed != 0 ? seed : 1;
}

uint16_t As5600Sim::raw_angle() {
  double counts = motor_ != nullptr ? motor_->shaft_counts() : 0.0;
  if (motor_ != nullptr && motor_->mechanics().encoder_dir < 0) counts = -counts;
  long value = lround(floor(counts)) + offset_;
  if (noise_ > 0) {
    rng_ = rng_ * 1664525u + 1013904223u;  // LCG: deterministic per seed
    value += static_cast<long>((rng_ >> 16) % static_cast<uint32_t>(2 * noise_ + 1)) - noise_;
  }
  value %= 4096;
  if (value < 0) value += 4096;
  return static_cast<uint16_t>(value);
}

uint8_t As5600Sim::register_value(uint8_t reg) {
  switch (reg) {
    case 0x0B:  // STATUS: MD (magnet detected), or ML (too weak) without a magnet
      return magnet_ ? 0x20 : 0x10;
    case 0x0C:
    case 0x0E:
      latched_ = magnet_ ? raw_angle() : 0;
      return static_cast<uint8_t>(latched_ >> 8);
    case 0x0D:
    case 0x0F:
      return static_cast<uint8_t>(latched_ & 0xFF);
    default:
      return 0;
  }
}

bool As5600Sim::i2c_write(const uint8_t* data, size_t n) {
  if (!responding_) return false;
  if (n > 0) pointer_ = data[0];
  return true;
}

bool As5600Sim::i2c_read(uint8_t* out, size_t n) {
  if (!responding_) return false;
  for (size_t i = 0; i < n; ++i) {
    out[i] = register_value(pointer_);
    // The pointer advances, except that it stays on the low/high byte pair of the
    // angle registers (the datasheet's "no auto-increment past RAW ANGLE/ANGLE").
    if (pointer_ == 0x0D) {
      pointer_ = 0x0C;
    } else if (pointer_ == 0x0F) {
      pointer_ = 0x0E;
    } else {
      ++pointer_;
    }
  }
  return true;
}

}  // namespace sim
