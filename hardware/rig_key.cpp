#include "hardware/rig_key.h"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace flexlab {

namespace {

void sodium_ready() {
  static const bool ok = sodium_init() >= 0;
  if (!ok) throw std::runtime_error("libsodium: sodium_init failed");
}

[[noreturn]] void key_error(const std::string& path, const std::string& what) {
  throw std::invalid_argument("--key-file: " + path + ": " + what);
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

std::string octal_mode(mode_t m) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(m & 07777));
  return buf;
}

constexpr std::size_t kMaxKeyFileBytes = 4096;  // a key file is 65 bytes; anything this big is not one

}  // namespace

const char* const kInsecureNoKeyWarning =
    "WARNING: --insecure-no-key: the rig protocol runs WITHOUT AUTHENTICATION (the all-zero key).\n"
    "WARNING: anyone who can send a UDP datagram to the rig can arm it and command torque.\n"
    "WARNING: use it on an isolated machine only; otherwise give both sides --key-file KEY\n"
    "WARNING: (make one with: flexlab-rig --gen-key KEY).\n";

RigKey insecure_rig_key() { return RigKey{}; }

bool is_insecure(const RigKey& key) {
  std::uint8_t any = 0;
  for (std::uint8_t b : key.bytes) any |= b;
  return any == 0;
}

RigKey parse_rig_key(std::string_view text, const std::string& path) {
  RigKey key;
  std::size_t digits = 0;
  for (char c : text) {
    if (is_space(c)) continue;
    const int v = hex_value(c);
    if (v < 0) {
      key_error(path, "expected 64 hex digits (a 32-byte key), found a character that is not a hex digit");
    }
    if (digits < 2 * kRigKeyBytes) {
      key.bytes[digits / 2] = static_cast<std::uint8_t>(key.bytes[digits / 2] | (digits % 2 ? v : v << 4));
    }
    ++digits;
  }
  if (digits != 2 * kRigKeyBytes) {
    key_error(path, "expected 64 hex digits (a 32-byte key), found " + std::to_string(digits));
  }
  if (is_insecure(key)) {
    key_error(path, "holds the all-zero key, which authenticates nothing (it is --insecure-no-key's); "
                    "make a key with flexlab-rig --gen-key PATH");
  }
  return key;
}

RigKey load_rig_key(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) {
    const int e = errno;
    if (e == ELOOP) key_error(path, "is a symbolic link; give the key file itself");
    key_error(path, std::strerror(e));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) key_error(path, std::strerror(errno));
  if (!S_ISREG(st.st_mode)) key_error(path, "is not a regular file");
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    key_error(path, "may be read or written by group or others (mode " + octal_mode(st.st_mode) +
                        "); a key must be private: chmod 600 " + path);
  }
  if (st.st_size > static_cast<off_t>(kMaxKeyFileBytes)) {
    key_error(path, "is " + std::to_string(st.st_size) + " bytes; a key file is 64 hex digits");
  }
  std::string text(kMaxKeyFileBytes + 1, '\0');
  std::size_t got = 0;
  for (;;) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) key_error(path, std::strerror(errno));
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
    if (got > kMaxKeyFileBytes) key_error(path, "is too long; a key file is 64 hex digits");
  }
  text.resize(got);
  const RigKey key = parse_rig_key(text, path);
  sodium_memzero(text.data(), text.size());
  return key;
}

std::string rig_key_hex(const RigKey& key) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  s.reserve(2 * kRigKeyBytes);
  for (std::uint8_t b : key.bytes) {
    s.push_back(digits[b >> 4]);
    s.push_back(digits[b & 15]);
  }
  return s;
}

RigKey random_rig_key() {
  sodium_ready();
  RigKey key;
  do {
    randombytes_buf(key.bytes.data(), key.bytes.size());
  } while (is_insecure(key));
  return key;
}

RigKey write_new_rig_key(const std::string& path) {
  const RigKey key = random_rig_key();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) {
    const int e = errno;
    throw std::invalid_argument("--gen-key: " + path + ": " +
                                (e == EEXIST ? std::string("exists; not overwritten") : std::strerror(e)));
  }
  const std::string text = rig_key_hex(key) + "\n";
  std::size_t put = 0;
  while (put < text.size()) {
    const ssize_t n = ::write(fd, text.data() + put, text.size() - put);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int e = errno;
      ::close(fd);
      ::unlink(path.c_str());
      throw std::invalid_argument("--gen-key: " + path + ": " + std::strerror(e));
    }
    put += static_cast<std::size_t>(n);
  }
  // The mode asked at open() is cut by the umask; 0600 is what a key must have.
  bool ok = ::fchmod(fd, 0600) == 0 && ::fsync(fd) == 0;
  int e = ok ? 0 : errno;
  if (::close(fd) != 0 && ok) {
    ok = false;
    e = errno;
  }
  if (!ok) {
    ::unlink(path.c_str());
    throw std::invalid_argument("--gen-key: " + path + ": " + std::strerror(e));
  }
  return key;
}

}  // namespace flexlab
