// Command watchdog: the board stops its motors when no valid command arrived for a while.
//
// Armed by the first valid command after boot (a freshly reset board has nothing to
// stop), fed by every valid command (a frame that passes the checksum and parses, even one
// that is then refused), and tripped once per silence (the board stops what moves then). Times are micros() values; the
// arithmetic is unsigned, so it is correct across the 71-minute wrap of micros().
#pragma once

#include <stdint.h>

namespace mg {

class Watchdog {
 public:
  static constexpr uint32_t kDefaultTimeoutMs = 500;
  static constexpr uint32_t kMinTimeoutMs = 50;
  static constexpr uint32_t kMaxTimeoutMs = 60000;

  void begin(uint32_t timeout_ms);
  // A valid command arrived: (re)start the countdown.
  void feed(uint32_t now_us);
  // True exactly once when the countdown runs out; the caller then stops the motors.
  bool check(uint32_t now_us);
  // False for an out-of-range timeout (the timeout is unchanged then).
  bool set_timeout_ms(uint32_t timeout_ms);

  uint32_t timeout_ms() const { return timeout_ms_; }
  bool armed() const { return armed_; }
  bool tripped() const { return tripped_; }
  uint32_t trips() const { return trips_; }

 private:
  uint32_t timeout_ms_ = kDefaultTimeoutMs;
  uint32_t last_feed_us_ = 0;
  bool armed_ = false;
  bool tripped_ = false;
  uint32_t trips_ = 0;
};

}  // namespace mg
