#include "watchdog.h"

namespace mg {

void Watchdog::begin(uint32_t timeout_ms) {
  if (!set_timeout_ms(timeout_ms)) timeout_ms_ = kDefaultTimeoutMs;
  armed_ = false;
  tripped_ = false;
  trips_ = 0;
  last_feed_us_ = 0;
}

void Watchdog::feed(uint32_t now_us) {
  last_feed_us_ = now_us;
  armed_ = true;
  tripped_ = false;
}

bool Watchdog::check(uint32_t now_us) {
  if (!armed_ || tripped_) return false;
  if (static_cast<uint32_t>(now_us - last_feed_us_) < timeout_ms_ * 1000UL) return false;
  tripped_ = true;
  ++trips_;
  return true;
}

bool Watchdog::set_timeout_ms(uint32_t timeout_ms) {
  if (timeout_ms < kMinTimeoutMs || timeout_ms > kMaxTimeoutMs) return false;
  timeout_ms_ = timeout_ms;
  return true;
}

}  // namespace mg
