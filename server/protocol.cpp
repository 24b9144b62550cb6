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

namespace {

// The 64 bytes both versions share; version 3 adds its subscription after them.
void put_header(const FrameHeader& h, std::size_t nodes, char* p) {
  put<std::uint32_t>(p, 0, kFrameMagic);
  put<std::uint16_t>(p, 4, h.version);
  put<std::uint16_t>(p, 6, kFrameType);
  put<std::uint64_t>(p, 8, h.first_seq);
  put<std::uint32_t>(p, 16, h.rows);
  put<std::uint32_t>(p, 20, h.cols);
  put<std::uint32_t>(p, 24, static_cast<std::uint32_t>(nodes));
  put<std::uint32_t>(p, 28, h.flags);
  put<double>(p, 32, h.t);
  put<double>(p, 40, h.real_time_factor);
  put<std::uint64_t>(p, 48, h.lost);
  put<std::uint32_t>(p, 56, h.state_size);
  put<std::uint32_t>(p, 60, h.epoch);
  if (h.version >= 3) {
    put<std::uint32_t>(p, 64, h.subscription);
    put<std::uint32_t>(p, 68, 0);
  }
}

void check_pose_sets(const FramePoses& sets) {
  if (sets.rigid.size() != sets.poses.size() || sets.equilibrium.size() != sets.poses.size())
    throw std::invalid_argument("encode_frame: the rigid or equilibrium poses and the poses differ in size");
}

// Writes values of type V from doubles, advancing p.
template <class V>
void put_values(char*& p, const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i, p += sizeof(V)) put<V>(p, 0, static_cast<V>(v[i]));
}

template <class V>
void put_poses(char*& p, const FramePoses& sets) {
  for (const auto* set : {&sets.poses, &sets.rigid, &sets.equilibrium}) {
    for (const NodePose& n : *set) {
      const double v[7] = {n.position.x(), n.position.y(), n.position.z(), n.orientation.w(),
                           n.orientation.x(), n.orientation.y(), n.orientation.z()};
      put_values<V>(p, v, 7);
    }
  }
}

template <class V>
void put_v3_body(char* p, const FrameHeader& h, const double* rows, std::size_t ring_cols,
                 const std::vector<std::uint32_t>& columns, const FramePoses& sets, const double* state) {
  for (const std::uint32_t c : columns) {
    for (std::size_t r = 0; r < h.rows; ++r, p += sizeof(V)) put<V>(p, 0, static_cast<V>(rows[r * ring_cols + c]));
  }
  put_poses<V>(p, sets);
  put_values<V>(p, state, h.state_size);
}

}  // namespace

void encode_frame(const FrameHeader& h, const double* telemetry, const FramePoses& sets, const double* state,
                  std::string& out) {
  check_pose_sets(sets);
  FrameHeader v2 = h;
  v2.version = 2;
  v2.flags &= ~std::uint32_t{kFrameFloat32};
  const std::size_t nt = std::size_t{h.rows} * h.cols, np = sets.poses.size() * 7, ns = h.state_size;
  out.resize(kFrameHeaderBytes + 8 * (nt + 3 * np + ns));
  char* p = out.data();
  put_header(v2, sets.poses.size(), p);
  std::size_t off = kFrameHeaderBytes;
  if (nt) std::memcpy(p + off, telemetry, 8 * nt);
  off += 8 * nt;
  p += off;
  put_poses<double>(p, sets);
  if (ns) std::memcpy(p, state, 8 * ns);
}

void encode_frame_v3(const FrameHeader& h, const double* rows, std::size_t ring_cols,
                     const std::vector<std::uint32_t>& columns, const FramePoses& sets, const double* state,
                     std::string& out) {
  check_pose_sets(sets);
  for (const std::uint32_t c : columns) {
    if (c >= ring_cols) throw std::invalid_argument("encode_frame_v3: column " + std::to_string(c) + " outside the ring");
  }
  FrameHeader v3 = h;
  v3.version = 3;
  v3.cols = static_cast<std::uint32_t>(columns.size());
  const bool f32 = (h.flags & kFrameFloat32) != 0;
  const std::size_t size = f32 ? 4 : 8;
  const std::size_t nt = std::size_t{h.rows} * columns.size(), np = sets.poses.size() * 7, ns = h.state_size;
  out.resize(kFrameHeaderBytesV3 + size * (nt + 3 * np + ns));
  put_header(v3, sets.poses.size(), out.data());
  char* body = out.data() + kFrameHeaderBytesV3;
  if (f32) put_v3_body<float>(body, v3, rows, ring_cols, columns, sets, state);
  else put_v3_body<double>(body, v3, rows, ring_cols, columns, sets, state);
}

DecodedFrame decode_frame(const std::string& b) {
  if (b.size() < kFrameHeaderBytes) throw std::invalid_argument("frame: shorter than its header");
  const char* p = b.data();
  if (get<std::uint32_t>(p, 0) != kFrameMagic) throw std::invalid_argument("frame: bad magic");
  const std::uint16_t version = get<std::uint16_t>(p, 4);
  if (version != 2 && version != 3) throw std::invalid_argument("frame: other protocol version");
  if (get<std::uint16_t>(p, 6) != kFrameType) throw std::invalid_argument("frame: not a frame message");
  const std::size_t header = version == 3 ? kFrameHeaderBytesV3 : kFrameHeaderBytes;
  if (b.size() < header) throw std::invalid_argument("frame: shorter than its header");
  DecodedFrame f;
  FrameHeader& h = f.header;
  h.version = version;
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
  if (version == 3) h.subscription = get<std::uint32_t>(p, 64);
  const bool f32 = version == 3 && (h.flags & kFrameFloat32);
  const std::size_t size = f.bytes_per_value = f32 ? 4 : 8;
  const std::size_t nt = std::size_t{h.rows} * h.cols, np = std::size_t{h.nodes} * 7, ns = h.state_size;
  if (b.size() != header + size * (nt + 3 * np + ns)) throw std::invalid_argument("frame: size does not match its header");
  const auto value = [&](std::size_t i) {
    return f32 ? static_cast<double>(get<float>(p, header + 4 * i)) : get<double>(p, header + 8 * i);
  };
  const auto read = [&](std::size_t first, std::size_t n, std::vector<double>& v) {
    v.resize(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = value(first + i);
  };
  if (version == 3) {  // column-major on the wire, row-major here
    f.telemetry.resize(nt);
    for (std::size_t c = 0; c < h.cols; ++c)
      for (std::size_t r = 0; r < h.rows; ++r) f.telemetry[r * h.cols + c] = value(c * h.rows + r);
  } else {
    read(0, nt, f.telemetry);
  }
  read(nt, np, f.poses);
  read(nt + np, np, f.rigid_poses);
  read(nt + 2 * np, np, f.equilibrium_poses);
  read(nt + 3 * np, ns, f.state);
  return f;
}

}  // namespace flexlab
