// RigKey: the rig protocol's pre-shared key (docs/rig-protocol.md, "Keys"): 32 bytes
// that the host (NetworkRig) and the rig (flexlab-rig) both hold; every packet carries
// an HMAC-SHA-256 under it (hardware/rig_protocol.h).
//
// A key file holds 64 hex digits (either case; whitespace and newlines anywhere are
// ignored, nothing else is allowed) and must be a regular file that neither group nor
// others may read or write (mode 0600 or 0400): load_rig_key refuses anything else, as
// ssh refuses an unprotected private key. Make one with `flexlab-rig --gen-key PATH`
// (write_new_rig_key, from libsodium's randombytes_buf) or
// `(umask 077; openssl rand -hex 32 > PATH)`.
// The all-zero key is --insecure-no-key's (insecure_rig_key()): anyone can compute its
// MACs, so it authenticates nothing. A key file holding it is refused.
// Randomness is libsodium's (randombytes_buf: the kernel's getrandom).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace flexlab {

inline constexpr std::size_t kRigKeyBytes = 32;

struct RigKey {
  std::array<std::uint8_t, kRigKeyBytes> bytes{};
  bool operator==(const RigKey&) const = default;
};

/// --insecure-no-key's key: 32 zero bytes (documented, so both sides agree on it).
RigKey insecure_rig_key();
/// True for the all-zero key (no key at all).
bool is_insecure(const RigKey& key);

/// The key in a key file. std::invalid_argument whose message starts with
/// "--key-file: PATH: " and says what is wrong: the file is missing or unreadable, not
/// a regular file, readable or writable by group or others ("chmod 600 PATH"), not
/// 64 hex digits, or the all-zero key.
RigKey load_rig_key(const std::string& path);
/// The key in a key file's text (64 hex digits, whitespace ignored); `path` names the
/// file in the std::invalid_argument ("--key-file: PATH: …").
RigKey parse_rig_key(std::string_view text, const std::string& path);
/// 64 lower-case hex digits.
std::string rig_key_hex(const RigKey& key);

/// A fresh random key (randombytes_buf).
RigKey random_rig_key();
/// Writes a fresh random key to a new file at path, mode 0600 (never over an existing
/// file), and returns it. std::invalid_argument "--gen-key: PATH: …" if it cannot.
RigKey write_new_rig_key(const std::string& path);

/// The warning --insecure-no-key prints on stderr at start (both flexlab-rig and the
/// host side's commands): several lines, ending in a newline.
extern const char* const kInsecureNoKeyWarning;

}  // namespace flexlab
