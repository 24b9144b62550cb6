// The WebSocket protocol's binary frame (docs/protocol.md, version kProtocolVersion):
// one message carries the latest state for the 3D view and every telemetry sample
// since the previous frame. Little-endian; the header is 64 bytes so every array
// after it starts on an 8-byte boundary (a browser reads them as Float64Array).
//
//   offset type  field
//    0     u32   magic 0x464C5846 ("FXLF" as bytes 46 58 4C 46 read little-endian)
//    4     u16   protocol version
//    6     u16   message type (1 = frame)
//    8     u64   seq of the first telemetry row (rows are numbered from 0 per session)
//   16     u32   telemetry rows R
//   20     u32   telemetry columns C (the "layout" message names them)
//   24     u32   nodes N
//   28     u32   state flags: bit 0 running, 1 paused, 2 faulted, 3 stopped
//   32     f64   t: simulated time of the state below [s]
//   40     f64   measured real-time factor (simulated s per wall s)
//   48     u64   telemetry rows this client lost since the previous frame (lagged)
//   56     u32   state size S (the true state, labels in the layout message)
//   60     u32   layout epoch (changes on reset/preset; the layout message comes first)
//   64     f64[R·C]   telemetry, row-major
//   …      f64[N·7]   node poses: position x, y, z [m], orientation quaternion w, x, y, z
//   …      f64[N·7]   the same nodes' rigid (ERLS) poses: the state with u = 0 (the
//                     undeformed ghost)
//   …      f64[N·7]   the same nodes' static-equilibrium poses: the same q with u = u_e(q),
//                     the deflection under gravity of the plant drawn (model/equilibrium.h);
//                     the page exaggerates about it: drawn = equilibrium + k·(pose − equilibrium)
//   …      f64[S]     the true state x at t
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/node_poses.h"
#include "server/telemetry_ring.h"

namespace flexlab {

/// The WebSocket protocol's version: in the hello, /api/version and every frame's header.
inline constexpr int kProtocolVersion = 2;

inline constexpr std::uint32_t kFrameMagic = 0x464C5846u;
inline constexpr std::uint16_t kFrameType = 1;
inline constexpr std::size_t kFrameHeaderBytes = 64;

enum FrameFlags : std::uint32_t { kFrameRunning = 1, kFramePaused = 2, kFrameFaulted = 4, kFrameStopped = 8 };

struct FrameHeader {
  std::uint64_t first_seq = 0;
  std::uint32_t rows = 0, cols = 0, nodes = 0, flags = 0;
  double t = 0, real_time_factor = 0;
  std::uint64_t lost = 0;
  std::uint32_t state_size = 0, epoch = 0;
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

/// Writes one frame into `out` (resized; its capacity is reused between frames).
/// telemetry: rows·cols values, row-major; state: state_size values. Throws
/// std::invalid_argument when the pose sets differ in size.
void encode_frame(const FrameHeader& h, const double* telemetry, const FramePoses& poses, const double* state,
                  std::string& out);

/// Reads a frame (the tests' client, and a check of the layout). Throws
/// std::invalid_argument when the bytes are not a whole frame of this version.
struct DecodedFrame {
  FrameHeader header;
  std::vector<double> telemetry, poses, rigid_poses, equilibrium_poses, state;
};
DecodedFrame decode_frame(const std::string& bytes);

}  // namespace flexlab
