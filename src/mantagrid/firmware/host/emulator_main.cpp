// Firmware-in-the-loop emulator: runs the real sketch (../mantagrid_actuator) and its
// sources on a simulated clock kept in step with real time, against simulated motors and
// AS5600 sensors, and serves the board's serial line on a pseudo-terminal or a TCP port.
//
//   mantagrid-emulator [--pty | --tcp PORT] [--id A0] [--axes 1] [options]
//
// On start it prints one line on stdout: "PTY <path>" or "TCP <port>" (the port actually
// bound; --tcp 0 picks a free one), then serves until SIGTERM/SIGINT or until its parent
// dies. Like an Uno (whose USB-serial chip pulses RESET when the port opens), the board is
// reset whenever a client opens the port, and prints its READY line after the boot delay
// (--no-reset-on-open turns that off). Run with --help for every option.
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>
#include <arpa/inet.h>
#if defined(__linux__)
#include <sys/prctl.h>
#endif

#include <deque>
#include <string>
#include <vector>

#include "arduino_shim.h"
#include "board.h"
#include "sim_motor.h"

namespace {

volatile sig_atomic_t g_stop = 0;

void on_signal(int) { g_stop = 1; }

struct Options {
  std::string id = "A0";
  int axes = 1;
  bool tcp = false;
  int tcp_port = 0;
  std::string host = "127.0.0.1";
  int watchdog_ms = 0;  // 0: the firmware default
  int boot_ms = 200;
  bool reset_on_open = true;
  bool baud_limit = true;
  long baud = 115200;
  int noise = 1;
  unsigned seed = 1;
  double um_per_rev = 40000.0;
  double start_um[mg::kMaxAxes] = {0.0, 0.0, 0.0};
  bool stall[mg::kMaxAxes] = {false, false, false};
  double stall_from_um[mg::kMaxAxes] = {0.0, 0.0, 0.0};
  bool lost_encoder[mg::kMaxAxes] = {false, false, false};
  double lost_after_ms[mg::kMaxAxes] = {0.0, 0.0, 0.0};
  bool verbose = false;
};

void usage() {
  fprintf(stderr,
          "usage: mantagrid-emulator [--pty | --tcp PORT] [options]\n"
          "  --pty                 serve on a pseudo-terminal (default); prints 'PTY <path>'\n"
          "  --tcp PORT            serve on TCP (0: any free port); prints 'TCP <port>'\n"
          "  --host ADDR           TCP address to bind (default 127.0.0.1)\n"
          "  --id ID               board id stored in the simulated EEPROM (default A0)\n"
          "  --axes N              number of axes, 1 to 3 (default 1)\n"
          "  --watchdog-ms MS      boot watchdog timeout (default: firmware's 500 ms)\n"
          "  --boot-ms MS          time from reset to READY (bootloader; default 200)\n"
          "  --no-reset-on-open    do not reset the board when a client opens the port\n"
          "  --no-baud-limit       deliver bytes at once instead of at 115200 baud\n"
          "  --baud BAUD           simulated line rate (default 115200)\n"
          "  --start-um AXIS:UM    carriage start height above the bottom end stop\n"
          "  --stall AXIS[:UM]     upward steps above UM are lost (default: all upward steps)\n"
          "  --lost-encoder AXIS[:MS]  the axis' AS5600 stops answering after MS ms\n"
          "  --noise COUNTS        encoder noise amplitude in counts (default 1)\n"
          "  --seed N              seed of the noise and magnet offsets (default 1)\n"
          "  --um-per-rev UM       true belt travel per revolution (default 40000)\n"
          "  --verbose             log connections and resets on stderr\n");
}

bool parse_axis_value(const char* text, int axes_max, int& axis, double& value, bool& has_value) {
  char* end = nullptr;
  const long a = strtol(text, &end, 10);
  if (end == text || a < 0 || a >= axes_max) return false;
  axis = static_cast<int>(a);
  has_value = false;
  if (*end == ':') {
    const char* start = end + 1;
    value = strtod(start, &end);
    if (end == start || *end != '\0') return false;
    has_value = true;
    return true;
  }
  return *end == '\0';
}

bool parse_options(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto next = [&](const char** out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    const char* v = nullptr;
    int axis = 0;
    double value = 0.0;
    bool has_value = false;
    if (arg == "--help" || arg == "-h") {
      usage();
      exit(0);
    } else if (arg == "--pty") {
      o.tcp = false;
    } else if (arg == "--tcp" && next(&v)) {
      o.tcp = true;
      o.tcp_port = atoi(v);
    } else if (arg == "--host" && next(&v)) {
      o.host = v;
    } else if (arg == "--id" && next(&v)) {
      o.id = v;
    } else if (arg == "--axes" && next(&v)) {
      o.axes = atoi(v);
    } else if (arg == "--watchdog-ms" && next(&v)) {
      o.watchdog_ms = atoi(v);
    } else if (arg == "--boot-ms" && next(&v)) {
      o.boot_ms = atoi(v);
    } else if (arg == "--no-reset-on-open") {
      o.reset_on_open = false;
    } else if (arg == "--no-baud-limit") {
      o.baud_limit = false;
    } else if (arg == "--baud" && next(&v)) {
      o.baud = atol(v);
    } else if (arg == "--noise" && next(&v)) {
      o.noise = atoi(v);
    } else if (arg == "--seed" && next(&v)) {
      o.seed = static_cast<unsigned>(strtoul(v, nullptr, 10));
    } else if (arg == "--um-per-rev" && next(&v)) {
      o.um_per_rev = atof(v);
    } else if (arg == "--verbose") {
      o.verbose = true;
    } else if (arg == "--start-um" && next(&v) &&
               parse_axis_value(v, mg::kMaxAxes, axis, value, has_value) && has_value) {
      o.start_um[axis] = value;
    } else if (arg == "--stall" && next(&v) &&
               parse_axis_value(v, mg::kMaxAxes, axis, value, has_value)) {
      o.stall[axis] = true;
      o.stall_from_um[axis] = has_value ? value : -1e12;
    } else if (arg == "--lost-encoder" && next(&v) &&
               parse_axis_value(v, mg::kMaxAxes, axis, value, has_value)) {
      o.lost_encoder[axis] = true;
      o.lost_after_ms[axis] = has_value ? value : 0.0;
    } else {
      fprintf(stderr, "mantagrid-emulator: bad or incomplete option '%s'\n", arg.c_str());
      usage();
      return false;
    }
  }
  mg::Identity identity;
  if (!identity.set_id(o.id.c_str()) || o.axes < 1 || o.axes > mg::kMaxAxes) {
    fprintf(stderr, "mantagrid-emulator: bad --id (1-8 of A-Z a-z 0-9 _ -) or --axes (1-3)\n");
    return false;
  }
  if (o.baud < 300 || o.boot_ms < 0 || o.tcp_port < 0 || o.tcp_port > 65535 || o.noise < 0 ||
      o.um_per_rev <= 0.0) {
    fprintf(stderr, "mantagrid-emulator: an option is out of range\n");
    return false;
  }
  return true;
}

uint64_t wall_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

// The hardware around the MCU: pins to motors, sensors on the I2C bus.
class World final : public shim::PinListener {
 public:
  World(const Options& o) : axes_(o.axes) {
    uint32_t rng = o.seed * 2654435761u + 1u;
    for (int a = 0; a < axes_; ++a) {
      sim::Mechanics m;
      m.um_per_rev = o.um_per_rev;
      motors_[a].configure(m, o.start_um[a]);
      motors_[a].set_stall(o.stall[a], o.stall_from_um[a]);
      rng = rng * 1664525u + 1013904223u;
      sensors_[a].configure(&motors_[a], static_cast<uint16_t>((rng >> 12) & 0x0FFF), o.noise,
                            rng ^ 0x9E3779B9u);
      shim::attach_i2c(mg::As5600::kAddress, &sensors_[a], axes_ == 1 ? -1 : a);
      lost_[a] = o.lost_encoder[a];
      lost_after_us_[a] = static_cast<uint64_t>(o.lost_after_ms[a] * 1000.0);
    }
    if (axes_ > 1) shim::enable_mux(mg::MuxChannel::kDefaultAddress);
    shim::set_pin_listener(this);
  }

  void pin_changed(uint8_t pin, uint8_t value) override {
    for (int a = 0; a < axes_; ++a) {
      if (pin == mg::cnc_shield::kStepPin[a] && value == HIGH) motors_[a].step_pulse();
      if (pin == mg::cnc_shield::kDirPin[a]) motors_[a].set_direction_pin(value == HIGH);
    }
    if (pin == mg::cnc_shield::kEnablePin) {
      for (int a = 0; a < axes_; ++a) motors_[a].set_enabled(value == LOW);
    }
  }

  void advance(uint64_t sim_us) {
    for (int a = 0; a < axes_; ++a) {
      if (lost_[a] && sim_us >= lost_after_us_[a] && sensors_[a].responding()) {
        sensors_[a].set_responding(false);
      }
    }
  }

 private:
  int axes_;
  sim::Motor motors_[mg::kMaxAxes];
  sim::As5600Sim sensors_[mg::kMaxAxes];
  bool lost_[mg::kMaxAxes] = {};
  uint64_t lost_after_us_[mg::kMaxAxes] = {};
};

// The serial endpoint: a pseudo-terminal master or a TCP listener with one client.
class Endpoint {
 public:
  virtual ~Endpoint() = default;
  virtual bool open(const Options& o) = 0;
  // Updates the connection state; true when a client has the port open.
  virtual bool poll_connection() = 0;
  // The descriptor to wait on for incoming bytes (or a new client), -1 for none.
  virtual int wait_fd() const = 0;
  // Appends received bytes; false when the client went away.
  virtual bool receive(std::deque<uint8_t>& into) = 0;
  // Writes some bytes; returns how many were taken (the rest waits), -1 on a lost client.
  virtual long send(const uint8_t* data, size_t n) = 0;
};

class PtyEndpoint final : public Endpoint {
 public:
  ~PtyEndpoint() override {
    if (master_ >= 0) close(master_);
  }
  bool open(const Options&) override {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) return false;
    const char* name = ptsname(master_);
    if (name == nullptr) return false;
    path_ = name;
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
    // Open the slave once to make it raw (no echo, no line editing) and close it again,
    // which also puts the master in the "no client" (hang-up) state until a client opens.
    const int slave = ::open(name, O_RDWR | O_NOCTTY);
    if (slave < 0) return false;
    termios t;
    if (tcgetattr(slave, &t) == 0) {
      cfmakeraw(&t);
      tcsetattr(slave, TCSANOW, &t);
    }
    close(slave);
    printf("PTY %s\n", name);
    fflush(stdout);
    return true;
  }
  bool poll_connection() override {
    pollfd p{master_, POLLIN, 0};
    if (poll(&p, 1, 0) < 0) return connected_;
    connected_ = (p.revents & POLLHUP) == 0;
    return connected_;
  }
  int wait_fd() const override { return connected_ ? master_ : -1; }
  bool receive(std::deque<uint8_t>& into) override {
    uint8_t buf[512];
    for (;;) {
      const ssize_t n = read(master_, buf, sizeof(buf));
      if (n > 0) {
        into.insert(into.end(), buf, buf + n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return true;
      return false;  // EIO: the client closed the port
    }
  }
  long send(const uint8_t* data, size_t n) override {
    const ssize_t w = write(master_, data, n);
    if (w >= 0) return w;
    return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
  }

 private:
  int master_ = -1;
  bool connected_ = false;
  std::string path_;
};

class TcpEndpoint final : public Endpoint {
 public:
  ~TcpEndpoint() override {
    if (client_ >= 0) close(client_);
    if (listener_ >= 0) close(listener_);
  }
  bool open(const Options& o) override {
    listener_ = socket(AF_INET, SOCK_STREAM, 0);
    if (listener_ < 0) return false;
    const int one = 1;
    setsockopt(listener_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(o.tcp_port));
    if (inet_pton(AF_INET, o.host.c_str(), &addr.sin_addr) != 1) return false;
    if (bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) return false;
    if (listen(listener_, 4) != 0) return false;
    socklen_t len = sizeof(addr);
    getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len);
    fcntl(listener_, F_SETFL, fcntl(listener_, F_GETFL) | O_NONBLOCK);
    printf("TCP %d\n", ntohs(addr.sin_port));
    fflush(stdout);
    return true;
  }
  bool poll_connection() override {
    if (client_ >= 0) return true;
    client_ = accept(listener_, nullptr, nullptr);
    if (client_ < 0) return false;
    fcntl(client_, F_SETFL, fcntl(client_, F_GETFL) | O_NONBLOCK);
    const int one = 1;
    setsockopt(client_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    return true;
  }
  int wait_fd() const override { return client_ >= 0 ? client_ : listener_; }
  bool receive(std::deque<uint8_t>& into) override {
    uint8_t buf[512];
    for (;;) {
      const ssize_t n = recv(client_, buf, sizeof(buf), 0);
      if (n > 0) {
        into.insert(into.end(), buf, buf + n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return true;
      drop();
      return false;  // 0: orderly close; other errors: reset
    }
  }
  long send(const uint8_t* data, size_t n) override {
    const ssize_t w = ::send(client_, data, n, MSG_NOSIGNAL);
    if (w >= 0) return w;
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    drop();
    return -1;
  }

 private:
  void drop() {
    if (client_ >= 0) close(client_);
    client_ = -1;
  }
  int listener_ = -1;
  int client_ = -1;
};

void write_identity_eeprom(const Options& o) {
  std::vector<uint8_t>& e = shim::eeprom();
  e[0] = 'M';
  e[1] = 'G';
  e[2] = 1;
  e[3] = static_cast<uint8_t>(o.axes);
  for (int i = 0; i <= mg::kMaxIdLength; ++i) {
    e[4 + i] = i < static_cast<int>(o.id.size()) ? static_cast<uint8_t>(o.id[i]) : 0;
  }
  const int wdt = o.watchdog_ms > 0 ? o.watchdog_ms : 0xFFFF;
  e[13] = static_cast<uint8_t>(wdt & 0xFF);
  e[14] = static_cast<uint8_t>((wdt >> 8) & 0xFF);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse_options(argc, argv, o)) return 2;
#if defined(__linux__)
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the test or benchmark that started us
#endif
  const pid_t parent = getppid();
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  signal(SIGPIPE, SIG_IGN);

  write_identity_eeprom(o);
  World world(o);
  Endpoint* endpoint = o.tcp ? static_cast<Endpoint*>(new TcpEndpoint())
                             : static_cast<Endpoint*>(new PtyEndpoint());
  if (!endpoint->open(o)) {
    fprintf(stderr, "mantagrid-emulator: cannot open the serial endpoint: %s\n", strerror(errno));
    delete endpoint;
    return 1;
  }

  const uint64_t isr_period_us = 1000000u / mg::StepGenerator::kIsrHz;  // 100 us
  const double bytes_per_us = o.baud_limit ? static_cast<double>(o.baud) / 10.0 / 1e6 : 1e9;
  uint64_t sim_us = 0;
  uint64_t wall_origin = wall_us();
  bool running = false;     // the firmware runs (not held in reset / in the bootloader)
  uint64_t boot_at_us = 0;  // when the bootloader hands over to setup()
  uint64_t boot_origin_us = 0;
  bool connected = false;
  double rx_credit = 0.0;
  double tx_credit = 0.0;
  std::deque<uint8_t> wire_rx;  // bytes on their way to the UART
  uint64_t overruns = 0;

  auto reset_board = [&](uint64_t now) {
    shim::reset_mcu();
    running = false;
    boot_at_us = now + static_cast<uint64_t>(o.boot_ms) * 1000u;
    wire_rx.clear();
    if (o.verbose) fprintf(stderr, "emulator: reset at %.3f s\n", now / 1e6);
  };
  reset_board(0);  // power-on

  while (!g_stop) {
    // ---- once per simulated millisecond: connection, I/O, and real-time pacing
    if (sim_us % 1000 == 0) {
      if (getppid() != parent) break;
      const bool now_connected = endpoint->poll_connection();
      if (now_connected && !connected) {
        if (o.verbose) fprintf(stderr, "emulator: client connected\n");
        if (o.reset_on_open) reset_board(sim_us);
      } else if (!now_connected && connected) {
        if (o.verbose) fprintf(stderr, "emulator: client left\n");
        wire_rx.clear();
        shim::serial_tx().clear();
      }
      connected = now_connected;
      if (connected && !endpoint->receive(wire_rx)) {
        connected = false;
        wire_rx.clear();
        shim::serial_tx().clear();
      }
      if (!connected) shim::serial_tx().clear();  // nobody listens: bytes are lost
      // Sleep until real time catches up with the simulation (waking early on input).
      const uint64_t now = wall_us() - wall_origin;
      if (sim_us > now) {
        const uint64_t wait = sim_us - now;
        const timespec ts{static_cast<time_t>(wait / 1000000u),
                          static_cast<long>((wait % 1000000u) * 1000u)};
        const int fd = endpoint->wait_fd();
        if (fd >= 0) {
          pollfd p{fd, POLLIN, 0};
          ppoll(&p, 1, &ts, nullptr);
        } else {
          nanosleep(&ts, nullptr);
        }
      } else if (now - sim_us > 200000u) {
        wall_origin += now - sim_us;  // far behind (descheduled): skip instead of racing
      }
    }

    // ---- one step-timer period
    sim_us += isr_period_us;
    world.advance(sim_us);
    if (!running) {
      wire_rx.clear();  // the bootloader swallows what arrives while it runs
      if (sim_us >= boot_at_us) {
        running = true;
        boot_origin_us = sim_us;
        shim::set_time_us(0);
        setup();
      }
      continue;
    }
    shim::set_time_us(sim_us - boot_origin_us);
    if (shim::timer_hz() != 0) shim::run_timer_isr();

    // The UART: bytes arrive at the line rate into the 64-byte receive buffer.
    rx_credit = wire_rx.empty() ? 0.0 : rx_credit + bytes_per_us * isr_period_us;
    while (!wire_rx.empty() && rx_credit >= 1.0) {
      if (!shim::serial_rx_push(wire_rx.front())) ++overruns;
      wire_rx.pop_front();
      rx_credit -= 1.0;
    }
    loop();
    std::deque<uint8_t>& tx = shim::serial_tx();
    tx_credit = tx.empty() ? 0.0 : tx_credit + bytes_per_us * isr_period_us;
    if (!tx.empty() && tx_credit >= 1.0 && connected) {
      uint8_t buf[256];
      size_t n = 0;
      while (n < sizeof(buf) && n < tx.size() && tx_credit >= 1.0) {
        buf[n] = tx[n];
        ++n;
        tx_credit -= 1.0;
      }
      const long sent = endpoint->send(buf, n);
      if (sent < 0) {
        connected = false;
        tx.clear();
      } else {
        tx.erase(tx.begin(), tx.begin() + sent);
      }
    }
  }
  if (o.verbose) fprintf(stderr, "emulator: exit (%llu receive overruns)\n",
                         static_cast<unsigned long long>(overruns));
  delete endpoint;
  return 0;
}
