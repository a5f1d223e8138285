#include "hal/linux/serial_frame_source.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hal::linux {
namespace {

struct BaudEntry {
  std::uint32_t baud;
  speed_t speed;
};

// Only the rates this libc defines; Linux has them all up to 4 Mbit/s, but whether a UART
// reaches them is the driver's business (the Pi's PL011 does 921600 and beyond from its clock).
constexpr BaudEntry kBauds[] = {
    {9600, B9600},       {19200, B19200},   {38400, B38400},
    {57600, B57600},     {115200, B115200}, {230400, B230400},
#ifdef B460800
    {460800, B460800},
#endif
#ifdef B500000
    {500000, B500000},
#endif
#ifdef B576000
    {576000, B576000},
#endif
#ifdef B921600
    {921600, B921600},
#endif
#ifdef B1000000
    {1000000, B1000000},
#endif
#ifdef B1152000
    {1152000, B1152000},
#endif
#ifdef B1500000
    {1500000, B1500000},
#endif
#ifdef B2000000
    {2000000, B2000000},
#endif
#ifdef B2500000
    {2500000, B2500000},
#endif
#ifdef B3000000
    {3000000, B3000000},
#endif
#ifdef B3500000
    {3500000, B3500000},
#endif
#ifdef B4000000
    {4000000, B4000000},
#endif
};

}  // namespace

bool baud_to_speed(std::uint32_t baud, unsigned int& speed) noexcept {
  for (const BaudEntry& e : kBauds) {
    if (e.baud == baud) {
      speed = static_cast<unsigned int>(e.speed);
      return true;
    }
  }
  return false;
}

std::string supported_bauds() {
  std::string s;
  for (const BaudEntry& e : kBauds) {
    s += (s.empty() ? "" : ", ") + std::to_string(e.baud);
  }
  return s;
}

core::Status configure_raw_tty(int fd, std::uint32_t baud, std::string& error) {
  unsigned int speed = 0;
  if (!baud_to_speed(baud, speed)) {
    error = "baud: " + std::to_string(baud) +
            " is not a supported rate (supported: " + supported_bauds() + ")";
    return core::Status::kInvalidArgument;
  }
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    error = std::string("tcgetattr: ") + std::strerror(errno);
    return core::Status::kIoError;
  }
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB);
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, static_cast<speed_t>(speed)) != 0 ||
      ::cfsetospeed(&t, static_cast<speed_t>(speed)) != 0) {
    error = "baud: the OS refused " + std::to_string(baud) + ": " + std::strerror(errno);
    return core::Status::kInvalidArgument;
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    error = std::string("tcsetattr: ") + std::strerror(errno);
    return core::Status::kIoError;
  }
  return core::Status::kOk;
}

SerialFrameSource::~SerialFrameSource() {
  close();
}

core::Status SerialFrameSource::open(const SerialSourceConfig& config, std::string& error) {
  close();
  fd_ = ::open(config.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    error = "serial.device: cannot open '" + config.device + "': " + std::strerror(errno);
    return core::Status::kIoError;
  }
  std::string why;
  const core::Status s = configure_raw_tty(fd_, config.baud, why);
  if (s != core::Status::kOk) {
    error = "serial." + why + " (device '" + config.device + "')";
    close();
    return s;
  }
  (void)::tcflush(fd_, TCIFLUSH);  // stale bytes from before we were listening
  deframer_.reset();
  return core::Status::kOk;
}

void SerialFrameSource::close() noexcept {
  stop();
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

void SerialFrameSource::read_loop() noexcept {
  pollfd p{};
  p.fd = fd_;
  p.events = POLLIN;
  while (!stop_requested()) {
    const int r = ::poll(&p, 1, 50);
    if (r <= 0) {
      continue;
    }
    if ((p.revents & (POLLHUP | POLLERR)) != 0 && (p.revents & POLLIN) == 0) {
      // The other end went away (pty closed, USB unplugged): a half frame is torn.
      deframer_.reset();
      ::usleep(10'000);  // avoid spinning on a hung-up line
      continue;
    }
    const ssize_t n = ::read(fd_, chunk_.data(), chunk_.size());
    if (n <= 0) {
      continue;
    }
    for (ssize_t i = 0; i < n; ++i) {
      switch (deframer_.feed(chunk_[static_cast<std::size_t>(i)])) {
        case core::protocol::CobsDeframer::Event::kFrame:
          accept(deframer_.frame(), deframer_.frame_size());
          break;
        case core::protocol::CobsDeframer::Event::kError:
          count_malformed();
          break;
        case core::protocol::CobsDeframer::Event::kNone:
          break;
      }
    }
  }
}

}  // namespace hal::linux
