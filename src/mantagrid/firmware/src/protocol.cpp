#include "protocol.h"

namespace mg {

uint8_t crc8(const uint8_t* data, size_t n, uint8_t crc) {
  for (size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (uint8_t bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x80) ? static_cast<uint8_t>((crc << 1) ^ 0x07) : static_cast<uint8_t>(crc << 1);
    }
  }
  return crc;
}

bool equals_flash(const char* text, const char* flash_text) {
  for (;; ++text, ++flash_text) {
    const char c = flash_char(flash_text);
    if (*text != c) return false;
    if (c == '\0') return true;
  }
}

const char* err_name(Err e) {
  switch (e) {
    case Err::None: return MG_FLASH("NONE");
    case Err::Checksum: return MG_FLASH("CHECKSUM");
    case Err::Malformed: return MG_FLASH("MALFORMED");
    case Err::Unknown: return MG_FLASH("UNKNOWN");
    case Err::Args: return MG_FLASH("ARGS");
    case Err::Axis: return MG_FLASH("AXIS");
    case Err::Limit: return MG_FLASH("LIMIT");
    case Err::Fault: return MG_FLASH("FAULT");
    case Err::Disabled: return MG_FLASH("DISABLED");
    case Err::NotHomed: return MG_FLASH("NOTHOMED");
    case Err::Busy: return MG_FLASH("BUSY");
    case Err::Overflow: return MG_FLASH("OVERFLOW");
    case Err::Storage: return MG_FLASH("STORAGE");
  }
  return MG_FLASH("NONE");
}

namespace {

char hex_digit(uint8_t v) { return static_cast<char>(v < 10 ? '0' + v : 'A' + (v - 10)); }

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parse_seq(const char* text, int32_t& out) {
  int32_t value = 0;
  uint8_t digits = 0;
  for (const char* p = text; *p != '\0'; ++p) {
    if (*p < '0' || *p > '9' || digits >= 5) return false;
    value = value * 10 + (*p - '0');
    ++digits;
  }
  if (digits == 0 || value > 65535) return false;
  out = value;
  return true;
}

}  // namespace

bool parse_int(const char* text, int32_t lo, int32_t hi, int32_t& out) {
  const char* p = text;
  bool negative = false;
  if (*p == '-') {
    negative = true;
    ++p;
  }
  int64_t value = 0;
  uint8_t digits = 0;
  for (; *p != '\0'; ++p) {
    if (*p < '0' || *p > '9' || digits >= 10) return false;
    value = value * 10 + (*p - '0');
    ++digits;
  }
  if (digits == 0) return false;
  if (negative) value = -value;
  if (value < lo || value > hi) return false;
  out = static_cast<int32_t>(value);
  return true;
}

Err parse_request(char* line, uint8_t len, Request& out) {
  out = Request();
  int star = -1;
  bool printable = true;
  for (uint8_t i = 0; i < len; ++i) {
    const char c = line[i];
    if (c < 0x20 || c > 0x7E) printable = false;
    if (c == '*') star = i;
  }
  // The checksum must be exactly two hex digits right after the last '*'.
  bool framed = star >= 0 && star + 3 == len;
  int received = -1;
  if (framed) {
    const int hi = hex_value(line[star + 1]);
    const int lo = hex_value(line[star + 2]);
    framed = hi >= 0 && lo >= 0;
    received = (hi << 4) | lo;
  }
  const uint8_t body_len = framed ? static_cast<uint8_t>(star) : len;
  const uint8_t computed = crc8(reinterpret_cast<const uint8_t*>(line), body_len);

  // Tokenise the body in place (after the checksum is computed over the raw bytes).
  const char* tokens[kMaxArgs + 2] = {};
  uint8_t count = 0;
  bool too_many = false;
  bool in_token = false;
  for (uint8_t i = 0; i < body_len; ++i) {
    if (line[i] == ' ') {
      line[i] = '\0';
      in_token = false;
    } else if (!in_token) {
      in_token = true;
      if (count < kMaxArgs + 2) {
        tokens[count++] = &line[i];
      } else {
        too_many = true;
      }
    }
  }
  line[body_len] = '\0';

  if (count > 0) {
    int32_t seq = 0;
    if (parse_seq(tokens[0], seq)) out.seq = seq;
  }
  if (!printable || !framed) return Err::Malformed;
  if (computed != received) return Err::Checksum;
  if (out.seq == kNoSeq || count < 2) return Err::Malformed;
  if (too_many) return Err::Args;
  out.cmd = tokens[1];
  out.argc = static_cast<uint8_t>(count - 2);
  for (uint8_t i = 0; i < out.argc; ++i) out.argv[i] = tokens[i + 2];
  return Err::None;
}

LineAssembler::Event LineAssembler::push(uint8_t byte) {
  if (byte == '\r') return Event::None;
  if (byte == '\n') {
    if (dropping_) {
      dropping_ = false;
      len_ = 0;
      return Event::None;
    }
    buf_[len_] = '\0';
    return Event::Line;  // the caller reads line()/length(), then calls reset()
  }
  if (dropping_) return Event::None;
  if (len_ >= kMaxLine) {
    dropping_ = true;
    len_ = 0;
    return Event::Overflow;
  }
  buf_[len_++] = static_cast<char>(byte);
  return Event::None;
}

void LineAssembler::reset() {
  len_ = 0;
  dropping_ = false;
}

void ReplyBuilder::clear() { len_ = 0; }

void ReplyBuilder::begin(int32_t seq) {
  len_ = 0;
  if (seq == kNoSeq) {
    put('-');
  } else {
    unsigned_integer(static_cast<uint32_t>(seq));
  }
}

void ReplyBuilder::put(char c) {
  // Keep room for " *CC\n".
  if (len_ + 5 < kMaxReply) buf_[len_++] = c;
}

void ReplyBuilder::separator() {
  if (len_ > 0) put(' ');
}

void ReplyBuilder::token(const char* text) {
  separator();
  for (const char* p = text; *p != '\0'; ++p) put(*p);
}

void ReplyBuilder::token_flash(const char* flash_text) {
  separator();
  for (char c = flash_char(flash_text); c != '\0'; c = flash_char(++flash_text)) put(c);
}

void ReplyBuilder::unsigned_integer(uint32_t value) {
  char digits[10];
  uint8_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0 && n < sizeof(digits));
  while (n > 0) put(digits[--n]);
}

void ReplyBuilder::integer(int32_t value) {
  separator();
  if (value < 0) {
    put('-');
    unsigned_integer(static_cast<uint32_t>(-(static_cast<int64_t>(value))));
  } else {
    unsigned_integer(static_cast<uint32_t>(value));
  }
}

void ReplyBuilder::hex8(uint8_t value) {
  separator();
  put(hex_digit(value >> 4));
  put(hex_digit(value & 0x0F));
}

void ReplyBuilder::key_value(const char* flash_key, uint32_t value) {
  token_flash(flash_key);
  put('=');
  unsigned_integer(value);
}

void ReplyBuilder::key_text(const char* flash_key, const char* text) {
  token_flash(flash_key);
  put('=');
  for (const char* p = text; *p != '\0'; ++p) put(*p);
}

const char* ReplyBuilder::finish(uint8_t& len) {
  buf_[len_++] = ' ';
  const uint8_t crc = crc8(reinterpret_cast<const uint8_t*>(buf_), len_);
  buf_[len_++] = '*';
  buf_[len_++] = hex_digit(crc >> 4);
  buf_[len_++] = hex_digit(crc & 0x0F);
  buf_[len_++] = '\n';
  len = len_;
  return buf_;
}

}  // namespace mg
