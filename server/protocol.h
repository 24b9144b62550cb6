// The WebSocket protocol's binary frame (docs/protocol.md §3.4): one message carries
// the latest state for the 3D view and every telemetry sample since the previous
// frame. Little-endian. Two versions, chosen per connection (`?protocol=3`):
//
//   offset type  field                                   (v2 = 64-byte header, v3 = 72)
//    0     u32   magic 0x464C5846 ("FXLF" as bytes 46 58 4C 46 read little-endian)
//    4     u16   protocol version: 2 or 3
//    6     u16   message type (1 = frame)
//    8     u64   seq of the first telemetry row (rows are numbered from 0 per session)
//   16     u32   telemetry rows R
//   20     u32   telemetry columns C (v2: the layout's; v3: the subscription's)
//   24     u32   nodes N
//   28     u32   flags: bit 0 running, 1 paused, 2 faulted, 3 stopped; v3 bit 4: values are float32
//   32     f64   t: simulated time of the state below [s]
//   40     f64   measured real-time factor (simulated s per wall s)
//   48     u64   telemetry rows this client lost since the previous frame (lagged)
//   56     u32   state size S (the true state, labels in the layout message)
//   60     u32   layout epoch (changes on reset/preset; the layout message comes first)
//   v3 only:
//   64     u32   subscription: the number the subscribe ack (or a subscription message) gave
//                the column list by; 0 = every layout column, as float64 (no subscribe yet)
//   68     u32   0 (reserved)
//   then, in the value type V (v2: always f64; v3: f32 when flag bit 4, else f64):
//          V[R·C]   telemetry: v2 row-major (row r, column c at r·C + c); v3 column-major
//                   (column c's R values at c·R + r: a constant column is one run for deflate)
//          V[N·7]   node poses: position x, y, z [m], orientation quaternion w, x, y, z
//          V[N·7]   the same nodes' rigid (ERLS) poses: the state with u = 0 (the
//                   undeformed ghost)
//          V[N·7]   the same nodes' static-equilibrium poses: the same q with u = u_e(q),
//                   the deflection under gravity of the plant drawn (model/equilibrium.h);
//                   the page exaggerates about it: drawn = equilibrium + k·(pose − equilibrium)
//          V[S]     the true state x at t
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/node_poses.h"
#include "server/telemetry_ring.h"

namespace flexlab {

/// The WebSocket protocol's newest version (/api/version); a connection speaks the one its
/// URL asks for (`?protocol=`, default kProtocolDefault), in its hello and every frame's header.
inline constexpr int kProtocolVersion = 3;
inline constexpr int kProtocolDefault = 2;  // a client that does not ask: version 2, unchanged
inline constexpr int kProtocolOldest = 2;

inline constexpr std::uint32_t kFrameMagic = 0x464C5846u;
inline constexpr std::uint16_t kFrameType = 1;
inline constexpr std::size_t kFrameHeaderBytes = 64;    // version 2
inline constexpr std::size_t kFrameHeaderBytesV3 = 72;  // version 3

enum FrameFlags : std::uint32_t {
  kFrameRunning = 1, kFramePaused = 2, kFrameFaulted = 4, kFrameStopped = 8,
  kFrameFloat32 = 16,  // version 3: the values are float32
};

struct FrameHeader {
  std::uint64_t first_seq = 0;
  std::uint32_t rows = 0, cols = 0, nodes = 0, flags = 0;
  double t = 0, real_time_factor = 0;
  std::uint64_t lost = 0;
  std::uint32_t state_size = 0, epoch = 0;
  std::uint16_t version = 2;       // 2 or 3
  std::uint32_t subscription = 0;  // version 3
};

/// The header of a frame of the rows `r` read from a ring of `cols` columns, with
/// `nodes` node poses and a state of `state_size` values.
FrameHeader frame_header(const TelemetryRing::ReadResult& r, std::size_t cols, std::size_t nodes,
                         std::size_t state_size, std::uint32_t flags, double real_time_factor,
                         std::uint32_t epoch);

/// A frame's node poses: the state's, the rigid (u = 0) and the static-equilibrium
/// (u = u_e(q)) ones, as many of each (none for a system without nodes).
struct FramePoses {
  const std::vector<NodePose>& poses;
  const std::vector<NodePose>& rigid;
  const std::vector<NodePose>& equilibrium;
};

/// Writes one version 2 frame into `out` (resized; its capacity is reused between frames).
/// telemetry: rows·cols values, row-major; state: state_size values. Throws
/// std::invalid_argument when the pose sets differ in size.
void encode_frame(const FrameHeader& h, const double* telemetry, const FramePoses& poses, const double* state,
                  std::string& out);

/// Writes one version 3 frame: of the ring's rows (h.rows rows of ring_cols values,
/// row-major) the columns `columns` (indices, in frame order; h.cols is their count),
/// column-major, as float32 when h.flags has kFrameFloat32 (else float64), then the
/// poses and the state in the same type. Throws std::invalid_argument when a column
/// index is outside the ring or the pose sets differ in size.
void encode_frame_v3(const FrameHeader& h, const double* rows, std::size_t ring_cols,
                     const std::vector<std::uint32_t>& columns, const FramePoses& poses, const double* state,
                     std::string& out);

/// Reads a frame of either version (the tests' client, and a check of the layout):
/// telemetry row-major in the frame's column order, every value as double. Throws
/// std::invalid_argument when the bytes are not a whole frame of version 2 or 3.
struct DecodedFrame {
  FrameHeader header;
  std::vector<double> telemetry, poses, rigid_poses, equilibrium_poses, state;
  std::size_t bytes_per_value = 8;
};
DecodedFrame decode_frame(const std::string& bytes);

}  // namespace flexlab
