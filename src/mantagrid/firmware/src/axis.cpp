#include "axis.h"

#include <math.h>

namespace mg {

namespace {

template <typename T>
T clamp_value(T v, T lo, T hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

int32_t abs32(int32_t v) { return v < 0 ? -v : v; }

}  // namespace

// ------------------------------------------------------------------ step generator
void StepGenerator::reset() {
  CriticalSection guard;
  rate_ = 0;
  steps_ = 0;
  acc_ = 0;
}

void StepGenerator::set_rate(int32_t steps_per_s) {
  steps_per_s = clamp_value<int32_t>(steps_per_s, -kIsrHz, kIsrHz);
  CriticalSection guard;
  rate_ = steps_per_s;
}

int32_t StepGenerator::rate() const {
  CriticalSection guard;
  return rate_;
}

int8_t StepGenerator::tick() {
  const int32_t rate = rate_;
  if (rate == 0) return 0;
  acc_ += rate > 0 ? rate : -rate;
  if (acc_ < kIsrHz) return 0;
  acc_ -= kIsrHz;
  const int8_t dir = rate > 0 ? 1 : -1;
  steps_ = steps_ + dir;
  return dir;
}

int32_t StepGenerator::steps() const {
  CriticalSection guard;
  return steps_;
}

// ------------------------------------------------------------------ axis
void Axis::begin(const AxisParams& params, As5600* encoder, uint32_t now_us) {
  params_ = params;
  encoder_ = encoder;
  offset_um_ = 0;
  faults_ = 0;
  watchdog_flag_ = false;
  enabled_ = true;
  homed_ = false;
  homing_ = false;
  home_speed_um_s_ = params.home_speed_um_s;
  encoder_failures_ = 0;
  magnet_countdown_ = 0;
  velocity_um_s_ = 0.0f;
  v_cmd_ = 0.0f;
  gen_.reset();
  if (encoder_ != nullptr && !encoder_->begin()) ++encoder_failures_;
  position_um_ = compute_position();
  target_um_ = position_um_;
  last_update_us_ = now_us;
  reset_velocity();
  restart_stall_window(now_us);
}

void Axis::reset_velocity() {
  history_next_ = 0;
  history_count_ = 0;
  sample_countdown_ = 0;
  since_sample_us_ = 0;
  velocity_um_s_ = 0.0f;
}

void Axis::sample_velocity(uint32_t dt_us) {
  since_sample_us_ += dt_us;
  if (sample_countdown_ > 0) {
    --sample_countdown_;
    return;
  }
  sample_countdown_ = kVelocityEvery - 1;
  const uint16_t period = static_cast<uint16_t>(since_sample_us_ > 65535 ? 65535 : since_sample_us_);
  since_sample_us_ = 0;
  if (history_count_ == kVelocityTaps) {
    // The oldest sample is in the slot about to be overwritten; the span from it to now is
    // every stored period but its own, plus this one.
    uint32_t span = period;
    for (uint8_t i = 0; i < kVelocityTaps; ++i) {
      if (i != history_next_) span += period_us_[i];
    }
    if (span > 0) {
      velocity_um_s_ = static_cast<float>(position_um_ - history_um_[history_next_]) * 1e6f /
                       static_cast<float>(span);
    }
  } else {
    ++history_count_;
  }
  history_um_[history_next_] = position_um_;
  period_us_[history_next_] = period;
  history_next_ = static_cast<uint8_t>((history_next_ + 1) % kVelocityTaps);
}

int32_t Axis::compute_position() const {
  if (encoder_ == nullptr || !encoder_->started()) return position_um_;
  const int64_t travel =
      static_cast<int64_t>(encoder_->counts()) * params_.um_per_rev / As5600::kCountsPerRev;
  return static_cast<int32_t>(params_.dir * travel) + offset_um_;
}

uint8_t Axis::flags() const {
  uint8_t f = faults_;
  if (homed_ && (position_um_ < params_.soft_min_um - params_.deadband_um ||
                 position_um_ > params_.soft_max_um + params_.deadband_um)) {
    f |= kFlagOutsideLimits;
  }
  if (watchdog_flag_) f |= kFlagWatchdog;
  if (!enabled_) f |= kFlagDisabled;
  if (!homed_) f |= kFlagNotHomed;
  if (homing_) f |= kFlagHoming;
  if (v_cmd_ != 0.0f || homing_) f |= kFlagMoving;
  return f;
}

void Axis::halt() {
  v_cmd_ = 0.0f;
  gen_.set_rate(0);
}

void Axis::fault(uint8_t flag) {
  faults_ |= flag;
  homing_ = false;
  enabled_ = false;
  halt();
  target_um_ = position_um_;
}

void Axis::restart_stall_window(uint32_t now_us) {
  window_start_us_ = now_us;
  window_steps_ = gen_.steps();
  window_position_um_ = position_um_;
}

bool Axis::check_stall(uint32_t now_us) {
  if (static_cast<uint32_t>(now_us - window_start_us_) <
      static_cast<uint32_t>(params_.stall_window_ms) * 1000UL) {
    return false;
  }
  const int32_t steps = gen_.steps() - window_steps_;
  const int32_t expected = static_cast<int32_t>(static_cast<int64_t>(steps) *
                                                params_.um_per_rev / params_.steps_per_rev);
  const int32_t actual = position_um_ - window_position_um_;
  restart_stall_window(now_us);
  int32_t threshold = params_.stall_min_motion_um;
  if (homing_) {
    // Half of what the homing speed covers in one window.
    const int32_t homing_motion = static_cast<int32_t>(
        static_cast<int64_t>(home_speed_um_s_) * params_.stall_window_ms / 2000);
    if (homing_motion < threshold) threshold = homing_motion;
  }
  if (abs32(expected) < threshold) return false;
  const int32_t followed = expected > 0 ? actual : -actual;
  return static_cast<int64_t>(followed) * 100 <
         static_cast<int64_t>(abs32(expected)) * params_.stall_follow_percent;
}

float Axis::desired_velocity() const {
  if (homing_) return -static_cast<float>(home_speed_um_s_);
  const int32_t error = target_um_ - position_um_;
  if (abs32(error) <= params_.deadband_um) return 0.0f;
  const float vmax = static_cast<float>(params_.max_speed_um_s);
  float v = params_.kp * static_cast<float>(error);
  v = clamp_value(v, -vmax, vmax);
  // Never faster than what the acceleration limit can still stop at the target.
  const float braking = sqrtf(2.0f * static_cast<float>(params_.max_accel_um_s2) *
                              static_cast<float>(abs32(error)));
  return clamp_value(v, -braking, braking);
}

void Axis::apply_velocity(float v_um_s) {
  v_cmd_ = v_um_s;
  const float steps = v_um_s * static_cast<float>(params_.steps_per_rev) /
                      static_cast<float>(params_.um_per_rev);
  gen_.set_rate(static_cast<int32_t>(lroundf(steps)));
}

void Axis::update(uint32_t now_us) {
  float dt = static_cast<float>(static_cast<uint32_t>(now_us - last_update_us_)) * 1e-6f;
  last_update_us_ = now_us;
  dt = clamp_value(dt, 0.0f, 0.05f);

  // Encoder: a few consecutive failed reads (or no magnet) are a latched fault.
  bool read_ok = encoder_ != nullptr && encoder_->update();
  if (read_ok && params_.magnet_check_every > 0) {
    if (magnet_countdown_ == 0) {
      magnet_countdown_ = params_.magnet_check_every;
      bool magnet = false;
      read_ok = encoder_->magnet_ok(magnet);
      if (read_ok && !magnet) fault(kFlagEncoder);
    }
    --magnet_countdown_;
  }
  if (read_ok) {
    encoder_failures_ = 0;
  } else if (encoder_failures_ < 255) {
    ++encoder_failures_;
  }
  if (encoder_failures_ >= params_.encoder_failures_to_fault && !(faults_ & kFlagEncoder)) {
    fault(kFlagEncoder);
  }
  if (read_ok) {
    position_um_ = compute_position();
    sample_velocity(static_cast<uint32_t>(dt * 1e6f + 0.5f));
  }

  if (!enabled_ || faults_ != 0) {
    halt();
    restart_stall_window(now_us);
    return;
  }
  if (!read_ok) return;  // a transient read failure: keep the last command for a period

  if (check_stall(now_us)) {
    if (homing_) {
      // Sensorless homing: the carriage reached the bottom end stop.
      homing_ = false;
      halt();
      offset_um_ -= position_um_;
      position_um_ = 0;
      reset_velocity();
      homed_ = true;
      target_um_ = params_.soft_min_um;  // back off the end stop
      restart_stall_window(now_us);
      return;
    }
    fault(kFlagStall);
    return;
  }

  const float desired = desired_velocity();
  const float dv = static_cast<float>(params_.max_accel_um_s2) * dt;
  float v = v_cmd_ + clamp_value(desired - v_cmd_, -dv, dv);
  if (desired == 0.0f && fabsf(v) <= dv) v = 0.0f;
  apply_velocity(v);
}

Err Axis::check_target(int32_t um) const {
  if (faults_ != 0) return Err::Fault;
  if (homing_) return Err::Busy;
  if (!homed_) return Err::NotHomed;
  if (!enabled_) return Err::Disabled;
  if (um < params_.soft_min_um || um > params_.soft_max_um) return Err::Limit;
  return Err::None;
}

void Axis::set_target(int32_t um) {
  target_um_ = um;
  watchdog_flag_ = false;
}

Err Axis::set_limits(int32_t min_um, int32_t max_um) {
  if (min_um < 0 || max_um > params_.stroke_um || min_um >= max_um) return Err::Limit;
  params_.soft_min_um = min_um;
  params_.soft_max_um = max_um;
  if (homed_ && !homing_) target_um_ = clamp_value(target_um_, min_um, max_um);
  return Err::None;
}

Err Axis::set_calibration(int32_t um_per_rev, int8_t dir) {
  if (um_per_rev < 1000 || um_per_rev > 2000000 || (dir != 1 && dir != -1)) return Err::Args;
  if (homing_) return Err::Busy;
  if (um_per_rev == params_.um_per_rev && dir == params_.dir) return Err::None;
  params_.um_per_rev = um_per_rev;
  params_.dir = dir;
  // The old reference means nothing on the new scale.
  homed_ = false;
  halt();
  position_um_ = compute_position();
  target_um_ = position_um_;
  reset_velocity();
  return Err::None;
}

Err Axis::zero(int32_t um) {
  if (um < 0 || um > params_.stroke_um) return Err::Limit;
  if (homing_) return Err::Busy;
  offset_um_ += um - position_um_;
  position_um_ = um;
  target_um_ = um;
  reset_velocity();
  homed_ = true;
  watchdog_flag_ = false;
  halt();
  restart_stall_window(last_update_us_);
  return Err::None;
}

Err Axis::home(int32_t speed_um_s) {
  if (speed_um_s < 1000 || speed_um_s > params_.max_speed_um_s) return Err::Args;
  if (faults_ != 0) return Err::Fault;
  if (!enabled_) return Err::Disabled;
  home_speed_um_s_ = speed_um_s;
  homing_ = true;
  homed_ = false;
  watchdog_flag_ = false;
  restart_stall_window(last_update_us_);
  return Err::None;
}

Err Axis::check_enable() const { return faults_ != 0 ? Err::Fault : Err::None; }

void Axis::enable() {
  if (faults_ != 0) return;
  if (!enabled_) {
    enabled_ = true;
    halt();
    target_um_ = position_um_;
    restart_stall_window(last_update_us_);
  }
  watchdog_flag_ = false;
}

void Axis::disable() {
  enabled_ = false;
  homing_ = false;
  halt();
  target_um_ = position_um_;
}

void Axis::stop() {
  if (homing_) {
    homing_ = false;  // aborted: still not homed
    target_um_ = position_um_;
    return;
  }
  if (!homed_ || !enabled_) {
    target_um_ = position_um_;
    return;
  }
  // Where the carriage stops when decelerating at the acceleration limit from now on.
  const float braking = v_cmd_ * fabsf(v_cmd_) / (2.0f * static_cast<float>(params_.max_accel_um_s2));
  const int32_t stop_at = position_um_ + static_cast<int32_t>(braking);
  const int32_t lo = position_um_ < params_.soft_min_um ? position_um_ : params_.soft_min_um;
  const int32_t hi = position_um_ > params_.soft_max_um ? position_um_ : params_.soft_max_um;
  target_um_ = clamp_value(stop_at, lo, hi);
}

void Axis::watchdog_stop() {
  stop();
  watchdog_flag_ = true;
}

void Axis::clear_faults() {
  if (faults_ & kFlagEncoder) homed_ = false;  // revolutions may have been missed
  faults_ = 0;
  watchdog_flag_ = false;
  encoder_failures_ = 0;
  target_um_ = position_um_;
}

}  // namespace mg
