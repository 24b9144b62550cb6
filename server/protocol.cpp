#include "server/protocol.h"

#include <bit>
#include <cstring>
#include <stdexcept>


namespace flexlab {

static_assert(std::endian::native == std::endian::little, "frames are written in the host's byte order");

namespace {

template <class T>
void put(char* p, std::size_t off, T v) {
  std::memcpy(p + off, &v, sizeof v);
}
template <class T>
T get(const char* p, std::size_t off) {
  T v;
  std::memcpy(&v, p + off, sizeof v);
  return v;
}

}  // namespace

FrameHeader frame_header(const TelemetryRing::ReadResult& r, std::size_t cols, std::size_t nodes,
                         std::size_t state_size, std::uint32_t flags, double real_time_factor,
                         std::uint32_t epoch) {
  FrameHeader h;
  h.first_seq = r.first_seq;
  h.rows = r.rows;
  h.cols = static_cast<std::uint32_t>(cols);
  h.nodes = static_cast<std::uint32_t>(nodes);
  h.flags = flags;
  h.t = r.t;
  h.real_time_factor = real_time_factor;
  h.lost = r.lost;
  h.state_size = static_cast<std::uint32_t>(state_size);
  h.epoch = epoch;
  return h;
}

void encode_frame(const FrameHeader& h, const double* telemetry, const FramePoses& sets, const double* state,
                  std::string& out) {
  const std::vector<NodePose>& poses = sets.poses;
  if (sets.rigid.size() != poses.size() || sets.equilibrium.size() != poses.size())
    throw std::invalid_argument("encode_frame: the rigid or equilibrium poses and the poses differ in size");
  const std::size_t nt = std::size_t{h.rows} * h.cols, np = poses.size() * 7, ns = h.state_size;
  out.resize(kFrameHeaderBytes + 8 * (nt + 3 * np + ns));
  char* p = out.data();
  put<std::uint32_t>(p, 0, kFrameMagic);
  put<std::uint16_t>(p, 4, static_cast<std::uint16_t>(kProtocolVersion));
  put<std::uint16_t>(p, 6, kFrameType);
  put<std::uint64_t>(p, 8, h.first_seq);
  put<std::uint32_t>(p, 16, h.rows);
  put<std::uint32_t>(p, 20, h.cols);
  put<std::uint32_t>(p, 24, static_cast<std::uint32_t>(poses.size()));
  put<std::uint32_t>(p, 28, h.flags);
  put<double>(p, 32, h.t);
  put<double>(p, 40, h.real_time_factor);
  put<std::uint64_t>(p, 48, h.lost);
  put<std::uint32_t>(p, 56, h.state_size);
  put<std::uint32_t>(p, 60, h.epoch);
  std::size_t off = kFrameHeaderBytes;
  if (nt) std::memcpy(p + off, telemetry, 8 * nt);
  off += 8 * nt;
  for (const auto* set : {&poses, &sets.rigid, &sets.equilibrium}) {
    for (const NodePose& n : *set) {
      const double v[7] = {n.position.x(), n.position.y(), n.position.z(), n.orientation.w(),
                           n.orientation.x(), n.orientation.y(), n.orientation.z()};
      std::memcpy(p + off, v, sizeof v);
      off += sizeof v;
    }
  }
  if (ns) std::memcpy(p + off, state, 8 * ns);
}

DecodedFrame decode_frame(const std::string& b) {
  if (b.size() < kFrameHeaderBytes) throw std::invalid_argument("frame: shorter than its header");
  const char* p = b.data();
  if (get<std::uint32_t>(p, 0) != kFrameMagic) throw std::invalid_argument("frame: bad magic");
  if (get<std::uint16_t>(p, 4) != kProtocolVersion) throw std::invalid_argument("frame: other protocol version");
  if (get<std::uint16_t>(p, 6) != kFrameType) throw std::invalid_argument("frame: not a frame message");
  DecodedFrame f;
  FrameHeader& h = f.header;
  h.first_seq = get<std::uint64_t>(p, 8);
  h.rows = get<std::uint32_t>(p, 16);
  h.cols = get<std::uint32_t>(p, 20);
  h.nodes = get<std::uint32_t>(p, 24);
  h.flags = get<std::uint32_t>(p, 28);
  h.t = get<double>(p, 32);
  h.real_time_factor = get<double>(p, 40);
  h.lost = get<std::uint64_t>(p, 48);
  h.state_size = get<std::uint32_t>(p, 56);
  h.epoch = get<std::uint32_t>(p, 60);
  const std::size_t nt = std::size_t{h.rows} * h.cols, np = std::size_t{h.nodes} * 7, ns = h.state_size;
  if (b.size() != kFrameHeaderBytes + 8 * (nt + 3 * np + ns)) throw std::invalid_argument("frame: size does not match its header");
  auto read = [&](std::size_t off, std::size_t n, std::vector<double>& v) {
    v.resize(n);
    if (n) std::memcpy(v.data(), p + off, 8 * n);
  };
  read(kFrameHeaderBytes, nt, f.telemetry);
  read(kFrameHeaderBytes + 8 * nt, np, f.poses);
  read(kFrameHeaderBytes + 8 * (nt + np), np, f.rigid_poses);
  read(kFrameHeaderBytes + 8 * (nt + 2 * np), np, f.equilibrium_poses);
  read(kFrameHeaderBytes + 8 * (nt + 3 * np), ns, f.state);
  return f;
}

}  // namespace flexlab
