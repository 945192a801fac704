// One actuator board: up to three axes, the serial protocol and the watchdog, tied
// together. Plain C++: the Arduino sketch and the host emulator drive the same Board
// through the small interfaces below (pins, serial output, identity storage).
#pragma once

#include <stdint.h>

#include "as5600.h"
#include "axis.h"
#include "protocol.h"
#include "watchdog.h"

namespace mg {

constexpr char kFirmwareVersion[] = "1.0.0";
constexpr uint8_t kMaxAxes = 3;
constexpr uint8_t kMaxIdLength = 8;

// CNC shield V3 pin map (X, Y, Z axes; the drivers share one active-low enable pin).
namespace cnc_shield {
constexpr uint8_t kStepPin[kMaxAxes] = {2, 3, 4};
constexpr uint8_t kDirPin[kMaxAxes] = {5, 6, 7};
constexpr uint8_t kEnablePin = 8;
}  // namespace cnc_shield

struct Identity {
  char id[kMaxIdLength + 1] = {'A', '0', '\0'};
  uint8_t axes = 1;
  // 1 to 8 characters of [A-Za-z0-9_-] and 1 to kMaxAxes axes.
  bool valid() const;
  bool set_id(const char* text);
};

class MotorPins {
 public:
  virtual void set_direction(uint8_t axis, bool high) = 0;
  virtual void step(uint8_t axis) = 0;               // one pulse on the STEP pin
  virtual void set_drivers_enabled(bool enabled) = 0;  // the shared EN pin

 protected:
  ~MotorPins() = default;
};

class Output {
 public:
  virtual void write(const char* data, uint8_t n) = 0;

 protected:
  ~Output() = default;
};

class IdentityStore {
 public:
  virtual bool save(const Identity& identity) = 0;

 protected:
  ~IdentityStore() = default;
};

struct Counters {
  uint32_t checksum = 0;   // frames with a bad CRC
  uint32_t malformed = 0;  // frames that do not follow the grammar
  uint32_t unknown = 0;    // valid frames with an unknown command
  uint32_t overflow = 0;   // lines longer than kMaxLine
  uint32_t refused = 0;    // valid commands answered with an error
  uint32_t watchdog_stops = 0;  // times the watchdog stopped moving axes
};

class Board {
 public:
  static constexpr uint32_t kControlPeriodUs = 2000;

  // Resets everything (as a power-on or reset does) and prints the READY line.
  // encoders: one per axis. store may be null (SETID then answers STORAGE).
  void begin(const Identity& identity, uint32_t watchdog_ms, const AxisParams& params,
             As5600* const* encoders, MotorPins* pins, Output* out, IdentityStore* store,
             uint32_t now_us);
  // One received byte.
  void feed(uint8_t byte, uint32_t now_us);
  // Call as often as possible: runs the control loop every kControlPeriodUs, the watchdog.
  void tick(uint32_t now_us);
  // Call from a timer interrupt at StepGenerator::kIsrHz.
  void step_isr();

  uint8_t axis_count() const { return identity_.axes; }
  Axis& axis(uint8_t index) { return axes_[index]; }
  const Identity& identity() const { return identity_; }
  const Counters& counters() const { return counters_; }
  const Watchdog& watchdog() const { return watchdog_; }

 private:
  void handle_line(uint32_t now_us);
  void send_error(int32_t seq, Err e, int16_t detail);
  void send();
  void print_ready();
  void update_drivers();
  // Each command handler fills the reply on success; on failure returns the error and
  // the axis it concerns (or -1).
  Err dispatch(const Request& req, ReplyBuilder& reply, int16_t& detail);
  Err cmd_target(const Request& req, int16_t& detail);
  Err cmd_axis_or_all(const Request& req, uint8_t& first, uint8_t& last, int16_t& detail);
  Err parse_axis(const char* text, uint8_t& axis, int16_t& detail);
  void reply_state(ReplyBuilder& reply);

  ReplyBuilder reply_;  // one shared reply buffer (RAM is 2 KB on the Uno)
  Identity identity_;
  Axis axes_[kMaxAxes];
  Watchdog watchdog_;
  Counters counters_;
  LineAssembler assembler_;
  MotorPins* pins_ = nullptr;
  Output* out_ = nullptr;
  IdentityStore* store_ = nullptr;
  uint32_t last_control_us_ = 0;
  bool dir_known_[kMaxAxes] = {};
  bool dir_level_[kMaxAxes] = {};
  bool drivers_enabled_ = false;
  bool drivers_known_ = false;
};

}  // namespace mg
