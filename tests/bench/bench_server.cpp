// Benchmarks of the live server's streaming path (issue "Live server"), on the
// live_lshape preset (nonlinear ERLS plant, discrete LQR, 1 kHz, live inputs):
//   build/tests/flexlab_bench --benchmark_filter=Server
// - BM_ServerSamplePack / BM_ServerSampleToRing / BM_ServerSamplePackAndRing: what
//   the session thread adds per control period for streaming — Recorder::pack of one
//   RecordedSample in the live layout and TelemetryRing::on_sample (one row copy and
//   the true state under the ring's mutex). Counter bytes_per_row.
// - BM_ServerLoopStep/<pull>: one whole period of the same Loop (BatchClock), plant
//   at rest (0) or under a constant 200 N/m spring pull of the tip 2 cm sideways (1):
//   what the streaming cost above is a part of. BM_ServerLoopStepAfterSleep/<pull>:
//   the same period timed after a 1 ms sleep, as the paced session thread runs it.
// - BM_ServerFrame/<rows>/<encoding>: one client's frame — TelemetryRing::read of <rows>
//   rows (33 = a 30 Hz display of a 1 kHz session), node_poses with a reused workspace,
//   encode_frame (0: protocol 2) or encode_frame_v3 (1, 2: protocol 3, 14 columns as
//   float64, float32) into a reused string. Counter bytes_per_frame. BM_ServerRingRead/<rows>
//   and BM_ServerFrameParts/<0 node_poses, 1 encode_frame>: the parts alone.
// - BM_ServerStatusJson: LiveSession::status() + "type" + dump() (sent to a client
//   whenever status_version() changes, not per frame). Counter bytes.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"
#include "model/node_poses.h"
#include "server/live_session.h"
#include "server/frame_poses.h"
#include "server/protocol.h"
#include "server/telemetry_ring.h"

using namespace flexlab;

namespace {

nlohmann::json live_lshape() {
  return json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json");
}

// The live session's Loop, built as LiveSession::build does (without its clock and sink).
struct LiveRun {
  std::shared_ptr<PreparedExperiment> prepared;
  PreparedRun run;
  explicit LiveRun(const std::shared_ptr<SampleSink>& sink = {}) {
    RunOptions ro;
    ro.first_run_only = true;
    ro.unbounded = true;
    ro.keep_samples = false;
    ro.live_inputs = true;
    ro.sink = sink;
    prepared = prepare_experiment(live_lshape(), FLEXLAB_CONFIG_DIR, ro);
    run = prepared_run(*prepared, 0);
  }
  Loop& loop() { return *run.loop; }
  std::size_t cols() { return loop().recorder().column_names().size(); }
  // LiveSession's ring size: 10 s of rows.
  std::size_t ring_capacity() const {
    return static_cast<std::size_t>(std::clamp(10.0 / run.design.Ts, 1024.0, 131072.0));
  }
};

// One period's values in the live layout, taken from the running rig.
struct Sample {
  Eigen::VectorXd x, y, r, u, d, applied, live, signals, est;
  RecordedSample s;
  explicit Sample(LiveRun& lr) {
    Loop& loop = lr.loop();
    for (int k = 0; k < 200; ++k) loop.step();
    const RecorderLayout& L = loop.recorder().layout();
    x = loop.rig().true_state();
    y = loop.rig().read().y;
    r = Eigen::VectorXd::Constant(L.reference_size, 1.5707963267948966);
    u = loop.rig().applied_torque();
    d = Eigen::VectorXd::Zero(L.num_actuators);
    applied = u;
    live = Eigen::VectorXd::Zero(4);
    signals = loop.controller().signals();
    est = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(L.estimate.size()));
    s.t = loop.next_time();
    s.true_state = L.true_state.empty() ? nullptr : &x;
    s.measurements = &y;
    s.reference = &r;
    s.command = &u;
    s.disturbance = &d;
    s.applied = &applied;
    s.controller_signals = &signals;
    s.estimate = L.estimate.empty() ? nullptr : &est;
    s.live_load = L.live_load ? &live : nullptr;
  }
};

void BM_ServerSamplePack(benchmark::State& state) {
  LiveRun lr;
  Sample smp(lr);
  std::vector<double> row(lr.cols());
  for (auto _ : state) {
    lr.loop().recorder().pack(smp.s, row.data());
    benchmark::DoNotOptimize(row.data());
    benchmark::ClobberMemory();
  }
  state.counters["cols"] = static_cast<double>(row.size());
}
BENCHMARK(BM_ServerSamplePack);

void BM_ServerSampleToRing(benchmark::State& state) {
  LiveRun lr;
  Sample smp(lr);
  std::vector<double> row(lr.cols());
  lr.loop().recorder().pack(smp.s, row.data());
  TelemetryRing ring(row.size(), lr.ring_capacity());
  for (auto _ : state) {
    row[0] += 1e-3;
    ring.on_sample(row.data(), row.size(), smp.x);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ServerSampleToRing);

void BM_ServerSamplePackAndRing(benchmark::State& state) {
  LiveRun lr;
  Sample smp(lr);
  std::vector<double> row(lr.cols());
  TelemetryRing ring(row.size(), lr.ring_capacity());
  for (auto _ : state) {
    smp.s.t += 1e-3;
    lr.loop().recorder().pack(smp.s, row.data());
    ring.on_sample(row.data(), row.size(), smp.x);
    benchmark::ClobberMemory();
  }
  state.counters["cols"] = static_cast<double>(row.size());
  state.counters["bytes_per_row"] = static_cast<double>(8 * (row.size() + smp.x.size()));
}
BENCHMARK(BM_ServerSamplePackAndRing);

// A ring behind a sink (the Loop needs a sink to call on_sample).
struct RingSink : SampleSink {
  std::shared_ptr<TelemetryRing> ring;
  void on_sample(const double* row, std::size_t n, const Eigen::VectorXd& x) override {
    if (ring) ring->on_sample(row, n, x);
  }
};

// The live Loop with its ring, 0.5 s in; with `pull`, a constant spring pull on the
// tip (200 N/m towards a point 2 cm off the tip along its direction of travel about
// the motor axis) and 2 s more, past its first transient.
struct SteppedRun {
  std::shared_ptr<RingSink> sink = std::make_shared<RingSink>();
  LiveRun lr{sink};
  explicit SteppedRun(bool pull) {
    sink->ring = std::make_shared<TelemetryRing>(lr.cols(), lr.ring_capacity());
    for (int k = 0; k < 500; ++k) lr.loop().step();
    if (!pull) return;
    const Mechanism& m = *lr.run.mechanism;
    const NodePose p0 = node_pose(m, lr.loop().rig().true_state(), m.tip_node);
    const MechanismJoint& j = m.joints[0];
    const Eigen::Vector3d tangent = j.axis0.cross(p0.position - j.point0).normalized();
    lr.loop().live()->spring_pull(m.tip_node + 1, p0.position + 0.02 * tangent, 200.0, 0.0);
    for (int k = 0; k < 2000; ++k) lr.loop().step();
  }
};

// One whole period back to back (BatchClock; plant at rest under the LQR, or pulled).
void BM_ServerLoopStep(benchmark::State& state) {
  SteppedRun r(state.range(0) != 0);
  Loop& loop = r.lr.loop();
  for (auto _ : state) {
    if (!loop.step()) state.SkipWithError(loop.result().error.c_str());
  }
  state.SetLabel(state.range(0) ? "spring pull" : "at rest");
}
BENCHMARK(BM_ServerLoopStep)->Arg(0)->Arg(1);

// The same period timed alone with a 1 ms sleep before each, as a live session
// runs it (caches and predictors cool down while the thread sleeps). 3 s of periods.
void BM_ServerLoopStepAfterSleep(benchmark::State& state) {
  SteppedRun r(state.range(0) != 0);
  Loop& loop = r.lr.loop();
  for (auto _ : state) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const auto t0 = std::chrono::steady_clock::now();
    if (!loop.step()) state.SkipWithError(loop.result().error.c_str());
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.SetLabel(state.range(0) ? "spring pull" : "at rest");
}
BENCHMARK(BM_ServerLoopStepAfterSleep)->Arg(0)->Arg(1)->UseManualTime()->Iterations(3000)->Unit(benchmark::kMicrosecond);

// A client's frame of `rows` rows (Arg 0) from a ring filled by the real Loop, encoded
// (Arg 1) as protocol 2 (0: every column, float64, row-major) or protocol 3 with the
// dashboard's 14 columns of the live L-shape (tests/load kPageColumns), column-major,
// as float64 (1) or float32 (2).
void BM_ServerFrame(benchmark::State& state) {
  const auto nrows = static_cast<std::size_t>(state.range(0));
  const int encoding = static_cast<int>(state.range(1));
  SteppedRun run(false);
  for (int k = 0; k < 1500; ++k) run.lr.loop().step();
  const TelemetryRing& ring = *run.sink->ring;
  const Mechanism& m = *run.lr.run.mechanism;
  std::vector<double> rows;
  Eigen::VectorXd x;
  std::vector<NodePose> poses;
  NodePoseWorkspace ws;
  std::string frame;
  std::vector<std::uint32_t> columns;
  for (std::uint32_t c = 0; c < 14; ++c) columns.push_back(c * 7 % static_cast<std::uint32_t>(ring.cols()));
  const std::uint64_t from = ring.next_seq() - nrows;
  for (auto _ : state) {
    const TelemetryRing::ReadResult r = ring.read(from, nrows, rows, x);
    node_poses(m, x, ws, poses);
    FrameHeader h = frame_header(r, ring.cols(), poses.size(), static_cast<std::size_t>(x.size()), kFrameRunning, 1.0, 1);
    if (encoding == 0) {
      encode_frame(h, rows.data(), {poses, poses, poses}, x.data(), frame);
    } else {
      h.version = 3;
      h.subscription = 1;
      if (encoding == 2) h.flags |= kFrameFloat32;
      encode_frame_v3(h, rows.data(), ring.cols(), columns, {poses, poses, poses}, x.data(), frame);
    }
    benchmark::DoNotOptimize(frame.data());
  }
  state.counters["bytes_per_frame"] = static_cast<double>(frame.size());
  state.counters["nodes"] = static_cast<double>(poses.size());
  state.SetLabel(encoding == 0 ? "protocol 2" : encoding == 1 ? "protocol 3, 14 columns, float64" : "protocol 3, 14 columns, float32");
}
BENCHMARK(BM_ServerFrame)->Args({1, 0})->Args({33, 0})->Args({1000, 0})->Args({33, 1})->Args({33, 2});

// TelemetryRing::read alone (it holds the ring's mutex, which the session thread's
// on_sample then waits for): 33 rows, and 4096 = WsOptions::max_frame_rows, what a
// client that fell behind reads in one frame.
void BM_ServerRingRead(benchmark::State& state) {
  const auto nrows = static_cast<std::size_t>(state.range(0));
  SteppedRun r(false);
  for (int k = 0; k < 4096; ++k) r.lr.loop().step();
  const TelemetryRing& ring = *r.sink->ring;
  std::vector<double> rows;
  Eigen::VectorXd x;
  const std::uint64_t from = ring.next_seq() - nrows;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ring.read(from, nrows, rows, x));
    benchmark::ClobberMemory();
  }
  state.counters["bytes"] = static_cast<double>(8 * rows.size());
}
BENCHMARK(BM_ServerRingRead)->Arg(33)->Arg(4096);

// node_poses (reused workspace) and encode_frame (33 rows) alone.
void BM_ServerFrameParts(benchmark::State& state) {
  const bool encode = state.range(0) != 0;
  SteppedRun r(false);
  for (int k = 0; k < 1000; ++k) r.lr.loop().step();
  const TelemetryRing& ring = *r.sink->ring;
  const Mechanism& m = *r.lr.run.mechanism;
  std::vector<double> rows;
  Eigen::VectorXd x;
  std::vector<NodePose> poses;
  NodePoseWorkspace ws;
  std::string frame;
  const TelemetryRing::ReadResult r0 = ring.read(ring.next_seq() - 33, 33, rows, x);
  node_poses(m, x, ws, poses);
  const FrameHeader h = frame_header(r0, ring.cols(), poses.size(), static_cast<std::size_t>(x.size()), 0, 0.0, 0);
  for (auto _ : state) {
    if (encode) {
      encode_frame(h, rows.data(), {poses, poses, poses}, x.data(), frame);
      benchmark::DoNotOptimize(frame.data());
    } else {
      node_poses(m, x, ws, poses);
      benchmark::DoNotOptimize(poses.data());
    }
    benchmark::ClobberMemory();
  }
  state.SetLabel(encode ? "encode_frame(33 rows)" : "node_poses");
}
BENCHMARK(BM_ServerFrameParts)->Arg(0)->Arg(1);

// A frame's three pose sets (server/frame_poses.h): q held (the equilibrium reused) or
// moved past the re-solve tolerance every call (a static_equilibrium solve per frame).
void BM_ServerFramePoses(benchmark::State& state) {
  const bool moving = state.range(0) != 0;
  SteppedRun r(false);
  for (int k = 0; k < 1000; ++k) r.lr.loop().step();
  const TelemetryRing& ring = *r.sink->ring;
  const std::shared_ptr<const Mechanism> m = r.lr.run.geometry->get();  // the plant's, as a session draws it
  std::vector<double> rows;
  Eigen::VectorXd x;
  ring.read(ring.next_seq() - 1, 1, rows, x);
  FramePoseBuilder b;
  b.build(m, x);
  double step = 2 * kEquilibriumRetolerance;
  for (auto _ : state) {
    if (moving) {
      x[x.size() - 1] += step;
      step = -step;
    }
    b.build(m, x);
    benchmark::DoNotOptimize(b.sets().equilibrium.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(moving ? "q moving: a solve per frame" : "q held");
}
BENCHMARK(BM_ServerFramePoses)->Arg(0)->Arg(1);

// The status message (a running LiveSession: its thread runs at 1 kHz meanwhile).
void BM_ServerStatusJson(benchmark::State& state) {
  LiveSessionOptions o;
  o.config_dir = FLEXLAB_CONFIG_DIR;
  LiveSession s("bench", SessionSource{live_lshape(), "live_lshape", ""}, o);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::string text;
  for (auto _ : state) {
    nlohmann::json st = s.status();
    st["type"] = "status";
    text = st.dump();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(text.size());
}
BENCHMARK(BM_ServerStatusJson)->Unit(benchmark::kMicrosecond);

}  // namespace
