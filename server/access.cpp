#include "server/access.h"

#include <boost/asio/ip/address.hpp>
#include <random>

#include "server/static_files.h"

namespace flexlab {

std::string random_hex(int bytes) {
  static constexpr char digits[] = "0123456789abcdef";
  std::random_device rd;
  std::string s;
  for (int i = 0; i < bytes; ++i) {
    const unsigned b = rd() & 0xff;
    s += digits[b >> 4];
    s += digits[b & 15];
  }
  return s;
}

std::string generate_token() { return random_hex(32); }

bool secrets_equal(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % (b.size() ? b.size() : 1)]);
  return diff == 0 && !a.empty();
}

namespace {

// "host:port", "[::1]:port", "host" → host (no brackets).
std::string_view host_part(std::string_view h) {
  if (!h.empty() && h.front() == '[') {
    const auto close = h.find(']');
    return close == std::string_view::npos ? std::string_view{} : h.substr(1, close - 1);
  }
  const auto colon = h.rfind(':');
  return colon == std::string_view::npos ? h : h.substr(0, colon);
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return out;
}

// Host names compare without case and without a final dot ("Lab.Example." is lab.example).
std::string host_name(std::string_view h) {
  std::string out = lower(h);
  if (out.size() > 1 && out.back() == '.') out.pop_back();
  return out;
}

bool host_name_allowed(const AccessPolicy& p, std::string_view host) {
  if (host.empty()) return false;
  const std::string h = host_name(host);
  if (h == "localhost") return true;
  boost::system::error_code ec;
  boost::asio::ip::make_address(h, ec);
  if (!ec) return true;  // an IP literal cannot be rebound
  for (const auto& a : p.allowed_hosts) {
    if (host_name(a) == h) return true;
  }
  return false;
}

}  // namespace

bool host_allowed(const AccessPolicy& p, std::string_view host_header) {
  return host_name_allowed(p, host_part(host_header));
}

namespace {

// "http://host[:port]" → host (no brackets, lower case) and port; false if malformed.
bool parse_http_origin(std::string_view origin, std::string& host, std::string& port) {
  constexpr std::string_view scheme = "http://";
  if (origin.substr(0, scheme.size()) != scheme) return false;
  const std::string_view hp = origin.substr(scheme.size());
  if (hp.empty() || hp.find_first_of("/?#@") != std::string_view::npos) return false;
  std::string_view h, p = "80";
  if (hp.front() == '[') {
    const auto close = hp.find(']');
    if (close == std::string_view::npos) return false;
    h = hp.substr(1, close - 1);
    const std::string_view rest = hp.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return false;
      p = rest.substr(1);
    }
  } else {
    const auto colon = hp.rfind(':');
    h = hp.substr(0, colon);
    if (colon != std::string_view::npos) p = hp.substr(colon + 1);
  }
  if (h.empty() || p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string_view::npos) return false;
  host = host_name(h);
  port = std::string(p);
  while (port.size() > 1 && port.front() == '0') port.erase(0, 1);
  return true;
}

bool loopback_name(const std::string& host) {
  if (host == "localhost") return true;
  boost::system::error_code ec;
  const auto a = boost::asio::ip::make_address(host, ec);
  return !ec && a.is_loopback();
}

}  // namespace

bool origin_allowed(const AccessPolicy& p, std::string_view origin, std::string_view host_header) {
  if (origin.empty()) return true;
  for (const auto& o : p.allowed_origins) {
    if (lower(o) == lower(origin)) return true;
  }
  std::string host, port;
  if (!parse_http_origin(origin, host, port)) return false;
  // The origin the client reached us by: the Host header (an allowed host), read as an
  // origin's host:port. Whatever port the client used (a port forward, a NAT): the page
  // came from the authority it now talks to.
  std::string own_host, own_port;
  if (host_allowed(p, host_header) && parse_http_origin("http://" + std::string(host_header), own_host, own_port) &&
      host == own_host && port == own_port) {
    return true;
  }
  // A loopback server: any loopback name at its port (a page from localhost:8080
  // talking to 127.0.0.1:8080); nothing else can reach a loopback socket.
  return p.loopback && loopback_name(host) && port == std::to_string(p.port);
}

namespace {

// An address as its key: IPv4 as it is, IPv6 as its /64 ("2001:db8:1:2::/64"),
// IPv4-mapped IPv6 as IPv4; "" if it is not an address.
std::string address_key(std::string_view text) {
  boost::system::error_code ec;
  auto a = boost::asio::ip::make_address(std::string(text), ec);
  if (ec) return "";
  if (a.is_v6() && a.to_v6().is_v4_mapped()) {
    a = boost::asio::ip::make_address_v4(boost::asio::ip::v4_mapped, a.to_v6());
  }
  if (a.is_v4()) return a.to_string();
  auto bytes = a.to_v6().to_bytes();
  for (std::size_t i = 8; i < bytes.size(); ++i) bytes[i] = 0;
  return boost::asio::ip::address_v6(bytes).to_string() + "/64";
}

}  // namespace

std::string client_key(std::string_view peer, std::string_view forwarded_for,
                       const std::vector<std::string>& trusted_proxies) {
  const std::string own = address_key(peer);
  const std::string key = own.empty() ? std::string(peer) : own;
  bool trusted = false;
  for (const auto& t : trusted_proxies) trusted = trusted || address_key(t) == key;
  if (!trusted || forwarded_for.empty()) return key;
  std::string_view last = forwarded_for.substr(forwarded_for.rfind(',') + 1);  // npos + 1 = 0
  while (!last.empty() && last.front() == ' ') last.remove_prefix(1);
  while (!last.empty() && last.back() == ' ') last.remove_suffix(1);
  const std::string forwarded = address_key(last);
  return forwarded.empty() ? key : forwarded;
}

namespace {

// "Bearer <secret>" carries `secret` (compared in constant time).
bool bearer_is(std::string_view authorization, std::string_view secret) {
  constexpr std::string_view bearer = "Bearer ";
  return authorization.substr(0, bearer.size()) == bearer && secrets_equal(authorization.substr(bearer.size()), secret);
}

}  // namespace

bool token_ok(const AccessPolicy& p, std::string_view authorization, std::string_view query_token) {
  if (p.token.empty()) return true;
  return bearer_is(authorization, p.token) || secrets_equal(query_token, p.token);
}

bool instructor_ok(const AccessPolicy& p, std::string_view authorization) {
  return !p.instructor_token.empty() && bearer_is(authorization, p.instructor_token);
}

std::string query_value(std::string_view target, std::string_view key) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return "";
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view kv = rest.substr(0, amp);
    const auto eq = kv.find('=');
    if (kv.substr(0, eq) == key && eq != std::string_view::npos) {
      std::string out;
      return url_decode(std::string(kv.substr(eq + 1)), out) ? out : "";
    }
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return "";
}

}  // namespace flexlab
