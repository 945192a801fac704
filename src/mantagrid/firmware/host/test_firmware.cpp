// Host unit tests of the firmware logic (../src), without the Arduino glue.
// Built and run by tests/hardware_emulated/test_firmware_in_the_loop.py; also by
// `python -m mantagrid.testing.firmware test`. Prints one line per failed check and a
// summary line.
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <string>
#include <vector>

#include "as5600.h"
#include "axis.h"
#include "board.h"
#include "protocol.h"
#include "sim_motor.h"
#include "watchdog.h"

namespace {

int g_checks = 0;
int g_failures = 0;

#define CHECK(cond)                                                        \
  do {                                                                     \
    ++g_checks;                                                            \
    if (!(cond)) {                                                         \
      ++g_failures;                                                        \
      printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond);               \
    }                                                                      \
  } while (0)

#define CHECK_EQ(a, b)                                                     \
  do {                                                                     \
    ++g_checks;                                                            \
    const long long va = static_cast<long long>(a);                        \
    const long long vb = static_cast<long long>(b);                        \
    if (va != vb) {                                                        \
      ++g_failures;                                                        \
      printf("FAIL %s:%d: %s == %s (%lld != %lld)\n", __FILE__, __LINE__, #a, #b, va, vb); \
    }                                                                      \
  } while (0)

// ------------------------------------------------------------------ fakes
// An AS5600 whose raw angle the test sets; can fail like a lost sensor.
class FakeSensorBus final : public mg::I2cBus {
 public:
  uint16_t raw = 0;
  bool ok = true;
  bool magnet = true;
  std::vector<uint8_t> writes;
  bool read_registers(uint8_t address, uint8_t reg, uint8_t* out, uint8_t n) override {
    if (!ok || address != mg::As5600::kAddress) return false;
    if (reg == mg::As5600::kRegStatus && n == 1) {
      out[0] = magnet ? 0x20 : 0x00;
      return true;
    }
    if (reg != mg::As5600::kRegRawAngle || n != 2) return false;
    out[0] = static_cast<uint8_t>((raw >> 8) & 0x0F);
    out[1] = static_cast<uint8_t>(raw & 0xFF);
    return true;
  }
  bool write_byte(uint8_t address, uint8_t value) override {
    writes.push_back(address);
    writes.push_back(value);
    return ok;
  }
};

// A simulated motor and sensor on a bus (the emulator's models).
class SimBus final : public mg::I2cBus {
 public:
  explicit SimBus(sim::As5600Sim* sensor) : sensor_(sensor) {}
  bool read_registers(uint8_t, uint8_t reg, uint8_t* out, uint8_t n) override {
    return sensor_->i2c_write(&reg, 1) && sensor_->i2c_read(out, n);
  }
  bool write_byte(uint8_t, uint8_t) override { return true; }

 private:
  sim::As5600Sim* sensor_;
};

class RecordingPins final : public mg::MotorPins {
 public:
  sim::Motor* motor = nullptr;
  long steps = 0;
  void set_direction(uint8_t, bool high) override {
    if (motor != nullptr) motor->set_direction_pin(high);
  }
  void step(uint8_t) override {
    ++steps;
    if (motor != nullptr) motor->step_pulse();
  }
  void set_drivers_enabled(bool enabled) override {
    if (motor != nullptr) motor->set_enabled(enabled);
  }
};

class StringOutput final : public mg::Output {
 public:
  std::string text;
  void write(const char* data, uint8_t n) override { text.append(data, n); }
  std::string take() {
    std::string t = text;
    text.clear();
    return t;
  }
};

std::string frame(const std::string& body) {
  const std::string b = body + " ";
  char tail[8];
  snprintf(tail, sizeof(tail), "*%02X\n",
           mg::crc8(reinterpret_cast<const uint8_t*>(b.data()), b.size()));
  return b + tail;
}

bool valid_reply_line(const std::string& line) {
  // "<body> *CC\n" with a matching CRC over "<body> ".
  if (line.size() < 5 || line.back() != '\n') return false;
  const size_t star = line.rfind('*');
  if (star == std::string::npos || star + 4 != line.size()) return false;
  const unsigned crc = static_cast<unsigned>(strtoul(line.substr(star + 1, 2).c_str(), nullptr, 16));
  return crc == mg::crc8(reinterpret_cast<const uint8_t*>(line.data()), star);
}

// ------------------------------------------------------------------ protocol
void test_crc8() {
  const char* check = "123456789";
  CHECK_EQ(mg::crc8(reinterpret_cast<const uint8_t*>(check), 9), 0xF4);  // CRC-8/SMBUS
  CHECK_EQ(mg::crc8(nullptr, 0), 0);
}

void test_parse_good_frame() {
  std::string f = frame("42 TGT 0 150000 1 -5");
  f.pop_back();  // the line end is not part of the line
  std::vector<char> buf(f.begin(), f.end());
  buf.push_back('\0');
  mg::Request req;
  CHECK(mg::parse_request(buf.data(), static_cast<uint8_t>(f.size()), req) == mg::Err::None);
  CHECK_EQ(req.seq, 42);
  CHECK(strcmp(req.cmd, "TGT") == 0);
  CHECK_EQ(req.argc, 4);
  CHECK(strcmp(req.argv[3], "-5") == 0);
}

mg::Err parse(const std::string& line, int32_t* seq = nullptr) {
  std::vector<char> buf(line.begin(), line.end());
  buf.push_back('\0');
  mg::Request req;
  const mg::Err e = mg::parse_request(buf.data(), static_cast<uint8_t>(line.size()), req);
  if (seq != nullptr) *seq = req.seq;
  return e;
}

std::string strip(std::string f) {
  f.pop_back();
  return f;
}

void test_parse_bad_frames() {
  int32_t seq = 0;
  CHECK(parse("1 ID") == mg::Err::Malformed);                   // no checksum
  CHECK(parse("1 ID *G0") == mg::Err::Malformed);               // not hex
  CHECK(parse("1 ID *0") == mg::Err::Malformed);                // one digit
  CHECK(parse("1 ID *000") == mg::Err::Malformed);              // three digits
  CHECK(parse("1 ID *") == mg::Err::Malformed);                 // nothing after '*'
  CHECK(parse("7 ID *00", &seq) == mg::Err::Checksum);          // wrong CRC
  CHECK_EQ(seq, 7);                                             // ... seq still echoed
  CHECK(parse(strip(frame("x ID")), &seq) == mg::Err::Malformed);  // seq not a number
  CHECK_EQ(seq, mg::kNoSeq);
  CHECK(parse(strip(frame("65536 ID"))) == mg::Err::Malformed);    // seq too large
  CHECK(parse(strip(frame("-1 ID"))) == mg::Err::Malformed);       // negative seq
  CHECK(parse(strip(frame("5"))) == mg::Err::Malformed);           // no command
  CHECK(parse(strip(frame(""))) == mg::Err::Malformed);            // nothing at all
  CHECK(parse(strip(frame("1 TGT 1 2 3 4 5 6 7 8 9"))) == mg::Err::Args);  // > 8 args
  std::string bad = strip(frame("3 ID"));
  bad[1] = '\x01';  // a control byte inside
  CHECK(parse(bad) == mg::Err::Malformed);
  CHECK(parse(strip(frame("65535 ST"))) == mg::Err::None);
  // Lower-case hex is accepted.
  std::string lower = strip(frame("9 ST"));
  for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'F' ? c + 32 : c);
  CHECK(parse(lower) == mg::Err::None);
}

void test_parse_int() {
  int32_t v = 0;
  CHECK(mg::parse_int("0", 0, 10, v) && v == 0);
  CHECK(mg::parse_int("-400000", -500000, 0, v) && v == -400000);
  CHECK(!mg::parse_int("", -10, 10, v));
  CHECK(!mg::parse_int("-", -10, 10, v));
  CHECK(!mg::parse_int("12a", 0, 100, v));
  CHECK(!mg::parse_int("+5", 0, 100, v));
  CHECK(!mg::parse_int("11", 0, 10, v));
  CHECK(!mg::parse_int("2147483648", -2147483647 - 1, 2147483647, v));
  CHECK(!mg::parse_int("12345678901", -2147483647 - 1, 2147483647, v));
}

void test_line_assembler() {
  mg::LineAssembler a;
  int overflows = 0;
  for (int i = 0; i < 300; ++i) {
    if (a.push('x') == mg::LineAssembler::Event::Overflow) ++overflows;
  }
  CHECK_EQ(overflows, 1);
  CHECK(a.push('\n') == mg::LineAssembler::Event::None);  // the dropped line ends silently
  const char* text = "1 ST *00";
  for (const char* p = text; *p; ++p) CHECK(a.push(static_cast<uint8_t>(*p)) == mg::LineAssembler::Event::None);
  CHECK(a.push('\r') == mg::LineAssembler::Event::None);
  CHECK(a.push('\n') == mg::LineAssembler::Event::Line);
  CHECK_EQ(a.length(), 8);
  CHECK(strcmp(a.line(), text) == 0);
}

// ------------------------------------------------------------------ AS5600
void test_wrap_delta() {
  CHECK_EQ(mg::wrap_delta(4095, 0), 1);
  CHECK_EQ(mg::wrap_delta(0, 4095), -1);
  CHECK_EQ(mg::wrap_delta(4000, 100), 196);
  CHECK_EQ(mg::wrap_delta(100, 4000), -196);
  CHECK_EQ(mg::wrap_delta(100, 200), 100);
  CHECK_EQ(mg::wrap_delta(0, 2047), 2047);
  CHECK_EQ(mg::wrap_delta(0, 2048), -2048);
}

void test_unwrapping() {
  FakeSensorBus bus;
  mg::As5600 enc(&bus);
  bus.raw = 4000;
  CHECK(enc.begin());
  CHECK_EQ(enc.counts(), 4000);
  const uint16_t forward[] = {4090, 5, 100, 2000, 4000, 10};
  const long expected[] = {4090, 4101, 4196, 6096, 8096, 8202};
  for (int i = 0; i < 6; ++i) {
    bus.raw = forward[i];
    CHECK(enc.update());
    CHECK_EQ(enc.counts(), expected[i]);
  }
  // Backwards through the wrap again.
  const uint16_t backward[] = {4050, 3000, 1500, 100, 4000};
  const long expected_back[] = {8146, 7096, 5596, 4196, 4000};
  for (int i = 0; i < 5; ++i) {
    bus.raw = backward[i];
    CHECK(enc.update());
    CHECK_EQ(enc.counts(), expected_back[i]);
  }
  // Many revolutions in steps of 1000 counts.
  const long before = enc.counts();
  uint16_t raw = bus.raw;
  for (int i = 0; i < 41; ++i) {
    raw = static_cast<uint16_t>((raw + 1000) % 4096);
    bus.raw = raw;
    enc.update();
  }
  CHECK_EQ(enc.counts() - before, 41000);
  // A failed read leaves the count alone.
  bus.ok = false;
  CHECK(!enc.update());
  CHECK_EQ(enc.counts() - before, 41000);
  // Magnet status.
  bus.ok = true;
  bool magnet = false;
  CHECK(enc.magnet_ok(magnet) && magnet);
  bus.magnet = false;
  CHECK(enc.magnet_ok(magnet) && !magnet);
}

void test_mux_channel() {
  FakeSensorBus bus;
  mg::MuxChannel ch(&bus, 2);
  uint8_t out[2];
  CHECK(ch.read_registers(mg::As5600::kAddress, mg::As5600::kRegRawAngle, out, 2));
  CHECK_EQ(bus.writes.size(), 2u);
  CHECK_EQ(bus.writes[0], 0x70);
  CHECK_EQ(bus.writes[1], 0x04);
}

// ------------------------------------------------------------------ axis
struct AxisRig {
  FakeSensorBus bus;
  mg::As5600 enc{&bus};
  mg::Axis axis;
  uint32_t now = 0;
  AxisRig() {
    bus.raw = 0;
    axis.begin(mg::AxisParams(), &enc, now);
  }
  // The step timer runs (steps are counted) but the magnet never moves: a stuck motor.
  void tick_timer() {
    for (int t = 0; t < 20; ++t) axis.generator().tick();
  }
  void run_ms(int ms) {
    for (int i = 0; i < ms / 2; ++i) {
      tick_timer();
      now += mg::Board::kControlPeriodUs;
      axis.update(now);
    }
  }
};

void test_soft_limits() {
  AxisRig r;
  CHECK(r.axis.check_target(100000) == mg::Err::NotHomed);
  CHECK(r.axis.zero(100000) == mg::Err::None);
  CHECK_EQ(r.axis.position_um(), 100000);
  CHECK(r.axis.check_target(100000) == mg::Err::None);
  CHECK(r.axis.check_target(4999) == mg::Err::Limit);
  CHECK(r.axis.check_target(395001) == mg::Err::Limit);
  CHECK(r.axis.check_target(5000) == mg::Err::None);
  CHECK(r.axis.check_target(395000) == mg::Err::None);
  CHECK(r.axis.set_limits(500, 100) == mg::Err::Limit);
  CHECK(r.axis.set_limits(-1, 100) == mg::Err::Limit);
  CHECK(r.axis.set_limits(0, 400001) == mg::Err::Limit);
  CHECK(r.axis.set_limits(20000, 300000) == mg::Err::None);
  CHECK(r.axis.check_target(10000) == mg::Err::Limit);
  CHECK(r.axis.check_target(310000) == mg::Err::Limit);
  CHECK(r.axis.zero(-5) == mg::Err::Limit);
  r.axis.disable();
  CHECK(r.axis.check_target(100000) == mg::Err::Disabled);
}

void test_controller_clamp_and_deadband() {
  AxisRig r;
  r.axis.zero(100000);
  // Far target: the command ramps at the acceleration limit, then saturates at max speed.
  r.axis.set_target(390000);
  const mg::AxisParams p;
  float previous = 0.0f;
  bool ramp_ok = true;
  for (int i = 0; i < 40; ++i) {  // 80 ms: shorter than the stall window
    r.tick_timer();
    r.now += mg::Board::kControlPeriodUs;
    r.axis.update(r.now);
    const float v = r.axis.commanded_velocity_um_s();
    if (v - previous > p.max_accel_um_s2 * 0.002f + 1.0f) ramp_ok = false;
    if (v > p.max_speed_um_s + 0.5f) ramp_ok = false;
    previous = v;
  }
  CHECK(ramp_ok);
  CHECK(previous > 0.0f);
  CHECK(r.axis.generator().rate() > 0);
  CHECK(r.axis.generator().rate() <= p.max_speed_um_s * p.steps_per_rev / p.um_per_rev);
  for (int i = 0; i < 100; ++i) {
    r.tick_timer();
    r.now += mg::Board::kControlPeriodUs;
    r.axis.update(r.now);
  }
  // ... (the encoder does not move, so a stall is flagged after its window)
  CHECK(r.axis.flags() & mg::kFlagStall);

  // Inside the deadband nothing moves; just outside, the P law gives kp * error.
  AxisRig d;
  d.axis.zero(100000);
  d.axis.set_target(100000 + p.deadband_um);
  d.run_ms(20);
  CHECK(d.axis.commanded_velocity_um_s() == 0.0f);
  CHECK_EQ(d.axis.generator().rate(), 0);
  d.axis.set_target(101000);
  d.run_ms(40);
  const float expected = p.kp * 1000.0f;
  CHECK(d.axis.commanded_velocity_um_s() > expected - 1.0f);
  CHECK(d.axis.commanded_velocity_um_s() < expected + 1.0f);
  d.axis.set_target(99000);
  d.run_ms(40);
  CHECK(d.axis.commanded_velocity_um_s() < -expected + 1.0f);
}

void test_stall_and_clear() {
  AxisRig r;
  r.axis.zero(100000);
  r.axis.set_target(300000);
  r.run_ms(600);
  CHECK(r.axis.flags() & mg::kFlagStall);
  CHECK(r.axis.flags() & mg::kFlagDisabled);
  CHECK_EQ(r.axis.generator().rate(), 0);
  CHECK(r.axis.check_target(200000) == mg::Err::Fault);
  CHECK(r.axis.check_enable() == mg::Err::Fault);
  r.axis.clear_faults();
  CHECK(!(r.axis.flags() & mg::kFlagStall));
  CHECK(r.axis.check_target(200000) == mg::Err::Disabled);
  r.axis.enable();
  CHECK(r.axis.check_target(200000) == mg::Err::None);
  CHECK(r.axis.homed());  // the encoder kept track: the reference is still good
}

void test_encoder_loss() {
  AxisRig r;
  r.axis.zero(100000);
  r.bus.ok = false;
  r.run_ms(4);
  CHECK(!(r.axis.flags() & mg::kFlagEncoder));  // one or two failed reads are tolerated
  r.run_ms(4);
  CHECK(r.axis.flags() & mg::kFlagEncoder);
  r.bus.ok = true;
  r.axis.clear_faults();
  CHECK(!r.axis.homed());  // revolutions may have been missed
  // No magnet is a fault too.
  AxisRig m;
  m.bus.magnet = false;
  m.run_ms(4);
  CHECK(m.axis.flags() & mg::kFlagEncoder);
}

// Closed loop with the simulated motor: steps move the magnet, the axis follows.
struct LoopRig {
  sim::Motor motor;
  sim::As5600Sim sensor;
  SimBus bus{&sensor};
  mg::As5600 enc{&bus};
  mg::Axis axis;
  uint32_t now = 0;
  LoopRig(double start_um, uint16_t offset) {
    motor.configure(sim::Mechanics(), start_um);
    sensor.configure(&motor, offset, 1, 7);
    axis.begin(mg::AxisParams(), &enc, now);
  }
  void run_ms(int ms) {
    for (int t = 0; t < ms * 10; ++t) {  // 100 us timer ticks
      const int8_t s = axis.generator().tick();
      if (s != 0) {
        motor.set_direction_pin(s > 0);
        motor.step_pulse();
      }
      now += 100;
      if (t % 20 == 19) axis.update(now);
    }
  }
};

void test_closed_loop_and_homing() {
  LoopRig r(50000.0, 4000);  // the magnet offset puts a 4095 -> 0 wrap right away
  CHECK(r.axis.home(20000) == mg::Err::None);
  CHECK(r.axis.flags() & mg::kFlagHoming);
  for (int i = 0; i < 400 && r.axis.homing(); ++i) r.run_ms(10);  // 50 mm at 20 mm/s
  CHECK(r.axis.homed());
  CHECK(!r.axis.homing());
  CHECK(r.motor.position_um() < 200.0);  // it found the bottom end stop ...
  CHECK(r.axis.position_um() < 200);
  r.run_ms(1000);                        // ... and backed off to the lower soft limit
  CHECK(labs(r.axis.position_um() - 5000) <= 200);
  r.axis.set_target(250000);
  r.run_ms(3000);
  CHECK(labs(r.axis.position_um() - 250000) <= 200);
  CHECK(fabs(r.motor.position_um() - 250000.0) <= 300.0);
  CHECK(!(r.axis.flags() & mg::kFlagStall));
  CHECK(!(r.axis.flags() & mg::kFlagMoving));
  bool quiet = true;  // at rest, the reported velocity stays near 0 despite encoder noise
  for (int i = 0; i < 50; ++i) {
    r.run_ms(10);
    if (labs(r.axis.velocity_um_s()) > 700) quiet = false;
  }
  CHECK(quiet);
  // An obstruction above 260 mm: the encoder stops following, the axis faults.
  r.motor.set_stall(true, 260000.0);
  r.axis.set_target(350000);
  r.run_ms(1500);
  CHECK(r.axis.flags() & mg::kFlagStall);
  CHECK(r.motor.position_um() < 262000.0);
}

void test_stop_and_watchdog_stop() {
  LoopRig r(0.0, 10);
  r.axis.zero(0);
  r.axis.set_target(300000);
  r.run_ms(800);
  CHECK(r.axis.flags() & mg::kFlagMoving);
  CHECK(labs(r.axis.velocity_um_s() - 150000) < 7500);  // cruising at the speed limit
  const int32_t at = r.axis.position_um();
  r.axis.watchdog_stop();
  CHECK(r.axis.flags() & mg::kFlagWatchdog);
  r.run_ms(500);
  CHECK(!(r.axis.flags() & mg::kFlagMoving));
  // Stopped within the braking distance (v^2 / 2a = 11 mm at full speed).
  CHECK(r.axis.position_um() - at < 12500);
  CHECK(r.axis.position_um() < 300000);
  r.axis.set_target(100000);
  CHECK(!(r.axis.flags() & mg::kFlagWatchdog));
}

// ------------------------------------------------------------------ watchdog
void test_watchdog() {
  mg::Watchdog w;
  w.begin(500);
  CHECK(!w.check(10000000));  // not armed before the first command
  w.feed(1000);
  CHECK(!w.check(1000 + 499999));
  CHECK(w.check(1000 + 500000));
  CHECK(!w.check(1000 + 900000));  // trips once per silence
  CHECK_EQ(w.trips(), 1u);
  w.feed(2000000);
  CHECK(!w.tripped());
  CHECK(w.check(2600000));
  CHECK_EQ(w.trips(), 2u);
  // Across the 32-bit wrap of micros().
  w.feed(0xFFFFFF00u);
  CHECK(!w.check(0xFFFFFF00u + 400000u));
  CHECK(w.check(0xFFFFFF00u + 500000u));
  CHECK(!w.set_timeout_ms(10));
  CHECK(w.set_timeout_ms(100));
  CHECK_EQ(w.timeout_ms(), 100u);
}

// ------------------------------------------------------------------ board
struct BoardRig {
  sim::Motor motor;
  sim::As5600Sim sensor;
  SimBus bus{&sensor};
  mg::As5600 enc{&bus};
  mg::As5600* encoders[mg::kMaxAxes] = {&enc, nullptr, nullptr};
  RecordingPins pins;
  StringOutput out;
  mg::Board board;
  uint32_t now = 0;
  BoardRig() {
    motor.configure(sim::Mechanics(), 0.0);
    sensor.configure(&motor, 1234, 1, 3);
    pins.motor = &motor;
    mg::Identity id;
    id.set_id("B7");
    board.begin(id, 500, mg::AxisParams(), encoders, &pins, &out, nullptr, now);
  }
  std::string send(const std::string& bytes) {
    for (char c : bytes) board.feed(static_cast<uint8_t>(c), now);
    return out.take();
  }
  void run_ms(int ms) {
    for (int t = 0; t < ms * 10; ++t) {
      board.step_isr();
      now += 100;
      board.tick(now);
    }
  }
};

void test_board_protocol() {
  BoardRig r;
  const std::string ready = r.out.take();
  CHECK(ready.rfind("READY id=B7 fw=1.0.0 axes=1 *", 0) == 0);
  CHECK(valid_reply_line(ready));
  CHECK(r.send(frame("1 ID")).rfind("1 OK ID B7 1.0.0 1 *", 0) == 0);
  // A corrupted frame is answered and counted; the next good frame works.
  std::string bad = frame("2 ID");
  bad[2] = 'X';
  CHECK(r.send(bad).rfind("2 ERR CHECKSUM *", 0) == 0);
  CHECK_EQ(r.board.counters().checksum, 1u);
  CHECK(r.send(frame("3 NOPE")).rfind("3 ERR UNKNOWN *", 0) == 0);
  CHECK(r.send("garbage\n").rfind("- ERR MALFORMED *", 0) == 0);
  CHECK(r.send(std::string(200, 'z') + "\n").rfind("- ERR OVERFLOW *", 0) == 0);
  CHECK(r.send(frame("4 TGT 0 100000")).rfind("4 ERR NOTHOMED 0 *", 0) == 0);
  CHECK(r.send(frame("5 ZERO 0")).rfind("5 OK ZERO *", 0) == 0);
  CHECK(r.send(frame("6 TGT 0 100000 0 200000")).rfind("6 ERR ARGS *", 0) == 0);
  CHECK(r.send(frame("7 TGT 1 100000")).rfind("7 ERR AXIS 1 *", 0) == 0);
  CHECK(r.send(frame("8 TGT 0 396000")).rfind("8 ERR LIMIT 0 *", 0) == 0);
  CHECK(r.send(frame("9 SETID C1 1")).rfind("9 ERR STORAGE *", 0) == 0);
  CHECK(r.send(frame("10 WDT 5")).rfind("10 ERR ARGS *", 0) == 0);
  CHECK(r.send(frame("11 TGT 0 50000")).rfind("11 OK TGT *", 0) == 0);
  r.run_ms(450);
  const std::string st = r.send(frame("12 ST"));
  CHECK(valid_reply_line(st));
  int axis = -1;
  long pos = 0, tgt = 0, vel = 0;
  unsigned flags = 0;
  CHECK(sscanf(st.c_str(), "12 OK ST %d %ld %ld %ld %x", &axis, &pos, &tgt, &vel, &flags) == 5);
  CHECK_EQ(tgt, 50000);
  CHECK(labs(pos - 50000) < 1000);
  const std::string errs = r.send(frame("13 ERRS"));
  CHECK(errs.rfind("13 OK ERRS cks=1 mal=1 unk=1 ovf=1 ref=6 wdt=0 *", 0) == 0);
}

void test_board_watchdog() {
  BoardRig r;
  r.send(frame("1 ZERO 0"));
  r.send(frame("2 TGT 0 300000"));
  r.run_ms(300);
  r.run_ms(400);  // no command for 700 ms
  CHECK_EQ(r.board.watchdog().trips(), 1u);
  CHECK_EQ(r.board.counters().watchdog_stops, 1u);
  CHECK(r.board.axis(0).flags() & mg::kFlagWatchdog);
  r.run_ms(300);
  CHECK(!(r.board.axis(0).flags() & mg::kFlagMoving));
  CHECK(r.motor.position_um() < 150000.0);  // it did not carry on to 300 mm
  // Silence while nothing moves trips the watchdog but stops (and counts) nothing.
  r.send(frame("3 ST"));
  r.run_ms(700);
  CHECK_EQ(r.board.watchdog().trips(), 2u);
  CHECK_EQ(r.board.counters().watchdog_stops, 1u);
}

void test_board_fuzz() {
  BoardRig r;
  r.out.take();
  uint32_t rng = 12345;
  int lines = 0;
  bool all_valid = true;
  for (int i = 0; i < 200000; ++i) {
    rng = rng * 1103515245u + 12345u;
    uint8_t byte = static_cast<uint8_t>(rng >> 16);
    if ((rng >> 8) % 13 == 0) byte = '\n';
    if ((rng >> 9) % 17 == 0) byte = '*';
    r.board.feed(byte, r.now);
    if (i % 50 == 0) {
      r.now += 100;
      r.board.tick(r.now);
    }
  }
  size_t start = 0;
  const std::string& text = r.out.text;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      all_valid = false;
      break;
    }
    if (!valid_reply_line(text.substr(start, end - start + 1))) all_valid = false;
    ++lines;
    start = end + 1;
  }
  CHECK(lines > 1000);
  CHECK(all_valid);
  r.send("\n");  // end whatever line the noise left open
  CHECK(r.send(frame("1 ID")).rfind("1 OK ID B7", 0) == 0);  // still answers
}

}  // namespace

int main() {
  test_crc8();
  test_parse_good_frame();
  test_parse_bad_frames();
  test_parse_int();
  test_line_assembler();
  test_wrap_delta();
  test_unwrapping();
  test_mux_channel();
  test_soft_limits();
  test_controller_clamp_and_deadband();
  test_stall_and_clear();
  test_encoder_loss();
  test_closed_loop_and_homing();
  test_stop_and_watchdog_stop();
  test_watchdog();
  test_board_protocol();
  test_board_watchdog();
  test_board_fuzz();
  printf("%d passed, %d failed\n", g_checks - g_failures, g_failures);
  return g_failures == 0 ? 0 : 1;
}
