// One linear axis: encoder calibration, P position controller, soft limits, stall
// detection, homing, enable/disable/stop. Plain C++: compiles on the Uno and the host.
//
// Units: positions in micrometres (um) of carriage travel in the hardware frame (0 at the
// bottom end stop, up to the stroke, 400000 um by default), velocities in um/s.
//
// Calibration: position = dir * counts * um_per_rev / 4096 + offset, where counts is the
// multi-turn AS5600 angle. ZERO and HOME set the offset. The motor is commanded in steps:
// a positive step rate moves the carriage up (position increasing); invert_motor flips the
// DIR pin level for a motor wired the other way round.
#pragma once

#include <stdint.h>

#include "as5600.h"
#include "protocol.h"

#if defined(__AVR__)
#include <avr/interrupt.h>
#include <avr/io.h>
#endif

namespace mg {

// Guards data shared with the step interrupt (no-op on the single-threaded host).
class CriticalSection {
 public:
#if defined(__AVR__)
  CriticalSection() : sreg_(SREG) { cli(); }
  ~CriticalSection() { SREG = sreg_; }

 private:
  uint8_t sreg_;
#else
  CriticalSection() {}
#endif
  CriticalSection(const CriticalSection&) = delete;
  CriticalSection& operator=(const CriticalSection&) = delete;
};

// Status bits of one axis, reported by ST as two hex digits.
enum AxisFlag : uint8_t {
  kFlagStall = 0x01,           // latched: commanded motion, encoder did not follow
  kFlagEncoder = 0x02,         // latched: encoder not answering or no magnet
  kFlagOutsideLimits = 0x04,   // position outside the soft limits (informational)
  kFlagWatchdog = 0x08,        // the watchdog stopped this axis (until TGT/EN/HOME/ZERO/CLR)
  kFlagDisabled = 0x10,        // the axis does not step (DIS, or a fault)
  kFlagNotHomed = 0x20,        // no position reference yet: targets are refused
  kFlagHoming = 0x40,          // sensorless homing in progress
  kFlagMoving = 0x80,          // the controller is commanding motion
};
constexpr uint8_t kLatchedFaults = kFlagStall | kFlagEncoder;

struct AxisParams {
  int32_t um_per_rev = 40000;          // carriage travel per motor revolution (GT2, 20 teeth)
  int8_t dir = 1;                      // +1: the AS5600 angle grows when the carriage goes up
  bool invert_motor = false;           // DIR pin low (instead of high) moves the carriage up
  int32_t steps_per_rev = 1600;        // 200 full steps x 8 microsteps (A4988 MS1+MS2)
  float kp = 15.0f;                    // 1/s: velocity command per unit of position error
  int32_t max_speed_um_s = 150000;
  int32_t max_accel_um_s2 = 1000000;
  int32_t deadband_um = 100;
  int32_t stroke_um = 400000;          // soft limits must lie in [0, stroke]
  int32_t soft_min_um = 5000;
  int32_t soft_max_um = 395000;
  uint16_t stall_window_ms = 200;
  int32_t stall_min_motion_um = 1500;  // commanded motion per window that is checked
  uint8_t stall_follow_percent = 30;   // encoder must show this share of it
  int32_t home_speed_um_s = 20000;
  uint8_t encoder_failures_to_fault = 3;  // consecutive failed reads
  uint8_t magnet_check_every = 25;        // control periods between STATUS reads
};

// DDA step generator driven by a fixed-rate timer interrupt (kIsrHz).
class StepGenerator {
 public:
  static constexpr int32_t kIsrHz = 10000;
  void reset();
  // Signed steps per second (clamped to +-kIsrHz). Safe to call outside the interrupt.
  void set_rate(int32_t steps_per_s);
  int32_t rate() const;
  // Interrupt: +1 or -1 when a step in that direction is due now, else 0.
  int8_t tick();
  // Signed steps emitted since reset (atomic read).
  int32_t steps() const;

 private:
  volatile int32_t rate_ = 0;
  volatile int32_t steps_ = 0;
  int32_t acc_ = 0;
};

class Axis {
 public:
  void begin(const AxisParams& params, As5600* encoder, uint32_t now_us);
  // One control period: read the encoder, check faults, run the controller.
  void update(uint32_t now_us);

  // Commands. Each returns Err::None or why it was refused (nothing changed then).
  Err check_target(int32_t um) const;
  void set_target(int32_t um);  // only after check_target() returned Err::None
  Err set_limits(int32_t min_um, int32_t max_um);
  Err set_calibration(int32_t um_per_rev, int8_t dir);
  Err zero(int32_t um);
  Err home(int32_t speed_um_s);
  Err check_enable() const;
  void enable();
  void disable();
  void stop();           // controlled stop at the nearest reachable point
  void watchdog_stop();  // stop() and raise the WATCHDOG flag
  void clear_faults();

  int32_t position_um() const { return position_um_; }
  int32_t target_um() const { return target_um_; }
  int32_t velocity_um_s() const { return static_cast<int32_t>(velocity_um_s_); }
  float commanded_velocity_um_s() const { return v_cmd_; }
  uint8_t flags() const;
  bool enabled() const { return enabled_; }
  bool homed() const { return homed_; }
  bool homing() const { return homing_; }
  const AxisParams& params() const { return params_; }
  StepGenerator& generator() { return gen_; }

 private:
  int32_t compute_position() const;
  void halt();
  void fault(uint8_t flag);
  void restart_stall_window(uint32_t now_us);
  bool check_stall(uint32_t now_us);
  float desired_velocity() const;
  void apply_velocity(float v_um_s);

  AxisParams params_;
  As5600* encoder_ = nullptr;
  int32_t offset_um_ = 0;
  int32_t position_um_ = 0;
  // Velocity: the position change over the last kVelocityTaps samples, one sample every
  // kVelocityEvery control periods (32 ms in all: the 1-count encoder noise stays small).
  static constexpr uint8_t kVelocityTaps = 8;
  static constexpr uint8_t kVelocityEvery = 2;
  void reset_velocity();
  void sample_velocity(uint32_t dt_us);
  int32_t history_um_[kVelocityTaps] = {};
  uint16_t period_us_[kVelocityTaps] = {};  // time from the previous sample to this one
  uint8_t history_next_ = 0;
  uint8_t history_count_ = 0;
  uint8_t sample_countdown_ = 0;
  uint32_t since_sample_us_ = 0;
  int32_t target_um_ = 0;
  float velocity_um_s_ = 0.0f;
  float v_cmd_ = 0.0f;
  uint8_t faults_ = 0;
  bool watchdog_flag_ = false;
  bool enabled_ = true;
  bool homed_ = false;
  bool homing_ = false;
  int32_t home_speed_um_s_ = 0;
  uint8_t encoder_failures_ = 0;
  uint8_t magnet_countdown_ = 0;
  uint32_t last_update_us_ = 0;
  uint32_t window_start_us_ = 0;
  int32_t window_steps_ = 0;
  int32_t window_position_um_ = 0;
  StepGenerator gen_;
};

}  // namespace mg
