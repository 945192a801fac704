#include "board.h"

#include <string.h>

namespace mg {

namespace {

bool id_char_ok(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
         c == '_' || c == '-';
}

// Commands that act on one axis or on all of them.
enum class AxisCommand : uint8_t { None, Enable, Disable, Stop, Clear };

AxisCommand axis_command(const char* cmd) {
  if (equals_flash(cmd, MG_FLASH("EN"))) return AxisCommand::Enable;
  if (equals_flash(cmd, MG_FLASH("DIS"))) return AxisCommand::Disable;
  if (equals_flash(cmd, MG_FLASH("STOP"))) return AxisCommand::Stop;
  if (equals_flash(cmd, MG_FLASH("CLR"))) return AxisCommand::Clear;
  return AxisCommand::None;
}

}  // namespace

bool Identity::valid() const {
  const size_t n = strnlen(id, sizeof(id));
  if (n == 0 || n > kMaxIdLength || axes < 1 || axes > kMaxAxes) return false;
  for (size_t i = 0; i < n; ++i) {
    if (!id_char_ok(id[i])) return false;
  }
  return true;
}

bool Identity::set_id(const char* text) {
  const size_t n = strlen(text);
  if (n == 0 || n > kMaxIdLength) return false;
  for (size_t i = 0; i < n; ++i) {
    if (!id_char_ok(text[i])) return false;
  }
  memcpy(id, text, n + 1);
  return true;
}

void Board::begin(const Identity& identity, uint32_t watchdog_ms, const AxisParams& params,
                  As5600* const* encoders, MotorPins* pins, Output* out, IdentityStore* store,
                  uint32_t now_us) {
  identity_ = identity.valid() ? identity : Identity();
  pins_ = pins;
  out_ = out;
  store_ = store;
  counters_ = Counters();
  assembler_.reset();
  watchdog_.begin(watchdog_ms);
  for (uint8_t i = 0; i < kMaxAxes; ++i) {
    dir_known_[i] = false;
    dir_level_[i] = false;
    axes_[i].begin(params, i < identity_.axes ? encoders[i] : nullptr, now_us);
  }
  drivers_known_ = false;
  last_control_us_ = now_us;
  update_drivers();
  print_ready();
}

void Board::print_ready() {
  reply_.clear();
  reply_.token_flash(MG_FLASH("READY"));
  reply_.key_text(MG_FLASH("id"), identity_.id);
  reply_.key_text(MG_FLASH("fw"), kFirmwareVersion);
  reply_.key_value(MG_FLASH("axes"), identity_.axes);
  send();
}

void Board::send() {
  uint8_t len = 0;
  const char* line = reply_.finish(len);
  if (out_ != nullptr) out_->write(line, len);
}

void Board::send_error(int32_t seq, Err e, int16_t detail) {
  reply_.begin(seq);  // discards a half-built success reply
  reply_.token_flash(MG_FLASH("ERR"));
  reply_.token_flash(err_name(e));
  if (detail >= 0) reply_.integer(detail);
  send();
}

void Board::update_drivers() {
  bool any = false;
  for (uint8_t i = 0; i < identity_.axes; ++i) any = any || axes_[i].enabled();
  if (pins_ != nullptr && (!drivers_known_ || any != drivers_enabled_)) {
    pins_->set_drivers_enabled(any);
  }
  drivers_enabled_ = any;
  drivers_known_ = true;
}

void Board::tick(uint32_t now_us) {
  if (static_cast<uint32_t>(now_us - last_control_us_) >= kControlPeriodUs) {
    // Keep a steady period; after a long stall of the loop, restart from now.
    last_control_us_ += kControlPeriodUs;
    if (static_cast<uint32_t>(now_us - last_control_us_) >= kControlPeriodUs) {
      last_control_us_ = now_us;
    }
    for (uint8_t i = 0; i < identity_.axes; ++i) axes_[i].update(now_us);
    update_drivers();
  }
  if (watchdog_.check(now_us)) {
    // Silence while nothing moves is harmless; only a stop of motion is flagged and counted.
    bool stopped = false;
    for (uint8_t i = 0; i < identity_.axes; ++i) {
      if (axes_[i].flags() & kFlagMoving) {
        axes_[i].watchdog_stop();
        stopped = true;
      }
    }
    if (stopped) ++counters_.watchdog_stops;
  }
}

void Board::step_isr() {
  if (pins_ == nullptr) return;
  for (uint8_t i = 0; i < identity_.axes; ++i) {
    const int8_t step = axes_[i].generator().tick();
    if (step == 0) continue;
    const bool level = (step > 0) != axes_[i].params().invert_motor;
    if (!dir_known_[i] || level != dir_level_[i]) {
      pins_->set_direction(i, level);
      dir_level_[i] = level;
      dir_known_[i] = true;
    }
    pins_->step(i);
  }
}

void Board::feed(uint8_t byte, uint32_t now_us) {
  switch (assembler_.push(byte)) {
    case LineAssembler::Event::None:
      return;
    case LineAssembler::Event::Overflow:
      ++counters_.overflow;
      send_error(kNoSeq, Err::Overflow, -1);
      return;
    case LineAssembler::Event::Line:
      if (assembler_.length() > 0) handle_line(now_us);
      assembler_.reset();
      return;
  }
}

void Board::handle_line(uint32_t now_us) {
  Request req;
  const Err parsed = parse_request(assembler_.line(), assembler_.length(), req);
  if (parsed != Err::None) {
    if (parsed == Err::Checksum) {
      ++counters_.checksum;
    } else if (parsed == Err::Malformed) {
      ++counters_.malformed;
    } else {
      ++counters_.refused;
    }
    send_error(req.seq, parsed, -1);
    return;
  }
  watchdog_.feed(now_us);
  reply_.begin(req.seq);
  reply_.token_flash(MG_FLASH("OK"));
  reply_.token(req.cmd);
  int16_t detail = -1;
  const Err result = dispatch(req, reply_, detail);
  if (result == Err::None) {
    send();
  } else {
    if (result == Err::Unknown) {
      ++counters_.unknown;
    } else {
      ++counters_.refused;
    }
    send_error(req.seq, result, detail);
  }
  update_drivers();
}

Err Board::parse_axis(const char* text, uint8_t& axis, int16_t& detail) {
  int32_t value = 0;
  if (!parse_int(text, 0, 255, value)) return Err::Args;
  if (value >= identity_.axes) {
    detail = static_cast<int16_t>(value);
    return Err::Axis;
  }
  axis = static_cast<uint8_t>(value);
  return Err::None;
}

Err Board::cmd_axis_or_all(const Request& req, uint8_t& first, uint8_t& last, int16_t& detail) {
  if (req.argc == 0) {
    first = 0;
    last = static_cast<uint8_t>(identity_.axes - 1);
    return Err::None;
  }
  if (req.argc != 1) return Err::Args;
  const Err e = parse_axis(req.argv[0], first, detail);
  last = first;
  return e;
}

Err Board::cmd_target(const Request& req, int16_t& detail) {
  if (req.argc == 0 || req.argc % 2 != 0 || req.argc / 2 > identity_.axes) return Err::Args;
  uint8_t axes[kMaxAxes] = {};
  int32_t targets[kMaxAxes] = {};
  bool seen[kMaxAxes] = {};
  const uint8_t n = static_cast<uint8_t>(req.argc / 2);
  // Check everything first: a TGT is applied whole or not at all.
  for (uint8_t i = 0; i < n; ++i) {
    Err e = parse_axis(req.argv[2 * i], axes[i], detail);
    if (e != Err::None) return e;
    if (seen[axes[i]]) return Err::Args;
    seen[axes[i]] = true;
    if (!parse_int(req.argv[2 * i + 1], -2000000000, 2000000000, targets[i])) return Err::Args;
    e = axes_[axes[i]].check_target(targets[i]);
    if (e != Err::None) {
      detail = axes[i];
      return e;
    }
  }
  for (uint8_t i = 0; i < n; ++i) axes_[axes[i]].set_target(targets[i]);
  return Err::None;
}

void Board::reply_state(ReplyBuilder& reply) {
  for (uint8_t i = 0; i < identity_.axes; ++i) {
    const Axis& a = axes_[i];
    reply.integer(i);
    reply.integer(a.position_um());
    reply.integer(a.target_um());
    reply.integer(a.velocity_um_s());
    reply.hex8(a.flags());
  }
}

Err Board::dispatch(const Request& req, ReplyBuilder& reply, int16_t& detail) {
  const char* cmd = req.cmd;
  uint8_t first = 0;
  uint8_t last = 0;
  if (equals_flash(cmd, MG_FLASH("ID"))) {
    if (req.argc != 0) return Err::Args;
    reply.token(identity_.id);
    reply.token(kFirmwareVersion);
    reply.integer(identity_.axes);
    return Err::None;
  }
  if (equals_flash(cmd, MG_FLASH("ST"))) {
    if (req.argc != 0) return Err::Args;
    reply_state(reply);
    return Err::None;
  }
  if (equals_flash(cmd, MG_FLASH("TGT"))) return cmd_target(req, detail);
  const bool zero = equals_flash(cmd, MG_FLASH("ZERO"));
  if (zero || equals_flash(cmd, MG_FLASH("HOME"))) {
    if (req.argc < 1 || req.argc > 2) return Err::Args;
    Err e = parse_axis(req.argv[0], first, detail);
    if (e != Err::None) return e;
    int32_t value = zero ? 0 : axes_[first].params().home_speed_um_s;
    if (req.argc == 2 && !parse_int(req.argv[1], -2000000000, 2000000000, value)) {
      return Err::Args;
    }
    e = zero ? axes_[first].zero(value) : axes_[first].home(value);
    if (e != Err::None) detail = first;
    return e;
  }
  const AxisCommand action = axis_command(cmd);
  if (action != AxisCommand::None) {
    const Err e = cmd_axis_or_all(req, first, last, detail);
    if (e != Err::None) return e;
    if (action == AxisCommand::Enable) {
      for (uint8_t i = first; i <= last; ++i) {
        if (axes_[i].check_enable() != Err::None) {
          detail = i;
          return Err::Fault;
        }
      }
    }
    for (uint8_t i = first; i <= last; ++i) {
      switch (action) {
        case AxisCommand::Enable: axes_[i].enable(); break;
        case AxisCommand::Disable: axes_[i].disable(); break;
        case AxisCommand::Stop: axes_[i].stop(); break;
        case AxisCommand::Clear: axes_[i].clear_faults(); break;
        case AxisCommand::None: break;
      }
    }
    return Err::None;
  }
  const bool limits = equals_flash(cmd, MG_FLASH("LIM"));
  if (limits || equals_flash(cmd, MG_FLASH("CAL"))) {
    if (req.argc != 3) return Err::Args;
    Err e = parse_axis(req.argv[0], first, detail);
    if (e != Err::None) return e;
    int32_t a = 0;
    int32_t b = 0;
    if (!parse_int(req.argv[1], -2000000000, 2000000000, a) ||
        !parse_int(req.argv[2], -2000000000, 2000000000, b)) {
      return Err::Args;
    }
    if (limits) {
      e = axes_[first].set_limits(a, b);
    } else {
      e = (b == 1 || b == -1) ? axes_[first].set_calibration(a, static_cast<int8_t>(b))
                              : Err::Args;
    }
    if (e != Err::None) detail = first;
    return e;
  }
  if (equals_flash(cmd, MG_FLASH("WDT"))) {
    int32_t ms = 0;
    if (req.argc != 1 || !parse_int(req.argv[0], 0, 2000000000, ms)) return Err::Args;
    return watchdog_.set_timeout_ms(static_cast<uint32_t>(ms)) ? Err::None : Err::Args;
  }
  if (equals_flash(cmd, MG_FLASH("ERRS"))) {
    if (req.argc != 0) return Err::Args;
    reply.key_value(MG_FLASH("cks"), counters_.checksum);
    reply.key_value(MG_FLASH("mal"), counters_.malformed);
    reply.key_value(MG_FLASH("unk"), counters_.unknown);
    reply.key_value(MG_FLASH("ovf"), counters_.overflow);
    reply.key_value(MG_FLASH("ref"), counters_.refused);
    reply.key_value(MG_FLASH("wdt"), counters_.watchdog_stops);
    return Err::None;
  }
  if (equals_flash(cmd, MG_FLASH("SETID"))) {
    if (req.argc != 2) return Err::Args;
    Identity next = identity_;
    int32_t axes = 0;
    if (!next.set_id(req.argv[0]) || !parse_int(req.argv[1], 1, kMaxAxes, axes)) {
      return Err::Args;
    }
    next.axes = static_cast<uint8_t>(axes);
    if (store_ == nullptr || !store_->save(next)) return Err::Storage;
    return Err::None;  // takes effect at the next reset
  }
  return Err::Unknown;
}

}  // namespace mg
