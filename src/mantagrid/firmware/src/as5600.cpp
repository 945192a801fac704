#include "as5600.h"

namespace mg {

bool MuxChannel::select() {
  if (parent_ == nullptr || channel_ > 7) return false;
  return parent_->write_byte(mux_address_, static_cast<uint8_t>(1u << channel_));
}

bool MuxChannel::read_registers(uint8_t address, uint8_t reg, uint8_t* out, uint8_t n) {
  return select() && parent_->read_registers(address, reg, out, n);
}

bool MuxChannel::write_byte(uint8_t address, uint8_t value) {
  return select() && parent_->write_byte(address, value);
}

int16_t wrap_delta(uint16_t previous, uint16_t now) {
  int16_t delta = static_cast<int16_t>((now & 0x0FFF) - (previous & 0x0FFF));
  if (delta > 2047) delta = static_cast<int16_t>(delta - 4096);
  if (delta < -2048) delta = static_cast<int16_t>(delta + 4096);
  return delta;
}

bool As5600::begin() {
  started_ = false;
  uint8_t buf[2] = {0, 0};
  if (bus_ == nullptr || !bus_->read_registers(kAddress, kRegRawAngle, buf, 2)) return false;
  raw_ = static_cast<uint16_t>(((buf[0] & 0x0F) << 8) | buf[1]);
  counts_ = raw_;
  started_ = true;
  return true;
}

bool As5600::update() {
  if (!started_) return begin();
  uint8_t buf[2] = {0, 0};
  if (bus_ == nullptr || !bus_->read_registers(kAddress, kRegRawAngle, buf, 2)) return false;
  feed(static_cast<uint16_t>(((buf[0] & 0x0F) << 8) | buf[1]));
  return true;
}

void As5600::feed(uint16_t raw) {
  raw &= 0x0FFF;
  if (!started_) {
    raw_ = raw;
    counts_ = raw;
    started_ = true;
    return;
  }
  counts_ += wrap_delta(raw_, raw);
  raw_ = raw;
}

bool As5600::magnet_ok(bool& ok) {
  uint8_t status = 0;
  if (bus_ == nullptr || !bus_->read_registers(kAddress, kRegStatus, &status, 1)) return false;
  // MD alone decides: many working mounts report "too weak"/"too strong" (ML/MH) too.
  ok = (status & kStatusMagnetDetected) != 0;
  return true;
}

}  // namespace mg
