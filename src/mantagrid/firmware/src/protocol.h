// Line framing of the mantagrid actuator protocol (see ../PROTOCOL.md).
//
// A frame is one line of printable ASCII:  <seq> <CMD> <args...> *<CC>\n
// where CC is the CRC-8 (polynomial 0x07, init 0x00, no reflection; "CRC-8/SMBUS") of every
// byte before the '*', written as two hex digits. Plain C++: compiles on the Uno and the host.
#pragma once

#include <stddef.h>
#include <stdint.h>

// Constant strings live in flash on the Uno (it has 2 KB of RAM): MG_FLASH("text") is such
// a string, read with flash_char(); on the host it is an ordinary string.
#if defined(__AVR__)
#include <avr/pgmspace.h>
#define MG_FLASH(text) PSTR(text)
#else
#define MG_FLASH(text) (text)
#endif

namespace mg {

inline char flash_char(const char* p) {
#if defined(__AVR__)
  return static_cast<char>(pgm_read_byte(p));
#else
  return *p;
#endif
}

// True if the RAM string text equals the flash string flash_text.
bool equals_flash(const char* text, const char* flash_text);

constexpr uint8_t kMaxLine = 96;    // longest accepted request, without the line end
constexpr uint8_t kMaxArgs = 8;     // most arguments after the command name
constexpr uint8_t kMaxReply = 160;  // longest reply, line end included
constexpr int32_t kNoSeq = -1;      // the sequence number of a request could not be read

// CRC-8/SMBUS of n bytes; chain calls by passing the previous result as crc.
uint8_t crc8(const uint8_t* data, size_t n, uint8_t crc = 0);

// Error codes of an "ERR" reply; the names (err_name) are what goes on the wire.
enum class Err : uint8_t {
  None = 0,
  Checksum,   // CHECKSUM: the CRC after '*' does not match
  Malformed,  // MALFORMED: no '*', bad hex, bad sequence number, no command, bad byte
  Unknown,    // UNKNOWN: unknown command name
  Args,       // ARGS: wrong number or form of arguments
  Axis,       // AXIS: axis index out of range
  Limit,      // LIMIT: a target or limit outside the soft limits / stroke
  Fault,      // FAULT: the axis has a latched fault (clear it with CLR)
  Disabled,   // DISABLED: the axis is disabled (enable it with EN)
  NotHomed,   // NOTHOMED: the axis has no position reference yet (HOME or ZERO first)
  Busy,       // BUSY: the axis is homing
  Overflow,   // OVERFLOW: the line was longer than kMaxLine bytes
  Storage,    // STORAGE: the identity could not be stored
};

// The wire name of an error code, as a flash string.
const char* err_name(Err e);

// A parsed request; the strings point into the line buffer given to parse_request.
struct Request {
  int32_t seq = kNoSeq;
  const char* cmd = nullptr;
  uint8_t argc = 0;
  const char* argv[kMaxArgs] = {};
};

// Parses a line (line end removed) in place. On an error, out.seq still holds the
// sequence number where it could be read (for the error reply), else kNoSeq.
Err parse_request(char* line, uint8_t len, Request& out);

// Strict decimal integer in [lo, hi]: optional '-', 1 to 10 digits, nothing else.
bool parse_int(const char* text, int32_t lo, int32_t hi, int32_t& out);

// Collects bytes into lines. Lines longer than kMaxLine are dropped up to their end and
// reported once as Overflow. '\r' is ignored; '\n' ends a line.
class LineAssembler {
 public:
  enum class Event : uint8_t { None, Line, Overflow };
  Event push(uint8_t byte);
  char* line() { return buf_; }
  uint8_t length() const { return len_; }
  void reset();

 private:
  char buf_[kMaxLine + 1] = {};
  uint8_t len_ = 0;
  bool dropping_ = false;
};

// Builds one reply line: "<seq>" then space-separated tokens, then " *CC\n" on finish().
class ReplyBuilder {
 public:
  void clear();             // an empty line (for the READY line)
  void begin(int32_t seq);  // "<seq>", or "-" for kNoSeq
  void token(const char* text);              // text in RAM
  void token_flash(const char* flash_text);  // text in flash (MG_FLASH)
  void integer(int32_t value);
  void unsigned_integer(uint32_t value);  // digits only, no separator
  void hex8(uint8_t value);
  void key_value(const char* flash_key, uint32_t value);   // key=value
  void key_text(const char* flash_key, const char* text);  // key=text
  // Appends the checksum and the line end; returns the whole line and its length.
  const char* finish(uint8_t& len);

 private:
  void put(char c);
  void separator();
  char buf_[kMaxReply] = {};
  uint8_t len_ = 0;
};

}  // namespace mg
