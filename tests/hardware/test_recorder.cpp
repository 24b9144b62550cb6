// Recorder: column layout and names, size checks, column access, CSV output.
#include "hardware/recorder.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace flexlab {
namespace test_recorder {

RecorderLayout layout() {
  RecorderLayout l;
  l.true_state = {"v", "x"};
  l.measurements = {"x"};
  l.reference_size = 1;
  l.num_actuators = 1;
  l.controller_signals = {"e"};
  l.estimate = {"v", "x"};
  return l;
}

void record_row(Recorder& r, double t) {
  const Eigen::VectorXd x = Eigen::Vector2d(t, 0.1 + t), y = Eigen::VectorXd::Constant(1, 1.0 / 3.0);
  const Eigen::VectorXd ref = Eigen::VectorXd::Constant(1, 1.0), u = Eigen::VectorXd::Constant(1, -t);
  const Eigen::VectorXd d = Eigen::VectorXd::Zero(1), e = Eigen::VectorXd::Constant(1, 1e-300);
  RecordedSample s{t, &x, &y, &ref, &u, &d, &u, &e, &x};
  r.record(s);
}

TEST(Recorder, ColumnsAreNamedByGroup) {
  Recorder r(layout(), 10);
  EXPECT_EQ(r.column_names(),
            (std::vector<std::string>{"t", "true.v", "true.x", "y.x", "ref.0", "cmd.0", "dist.0",
                                      "tau.0", "ctrl.e", "est.v", "est.x"}));
  for (int k = 0; k < 3; ++k) record_row(r, 0.1 * k);
  EXPECT_EQ(r.samples(), 3);
  EXPECT_EQ(r.column("true.x"), Eigen::Vector3d(0.1, 0.2, 0.1 + 0.2));
  EXPECT_EQ(r.value(2, "cmd.0"), -0.2);
  EXPECT_TRUE(r.has_column("y.x"));
  EXPECT_FALSE(r.has_column("x"));
  try {
    r.column("q");
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("no column 'q'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("y.x"), std::string::npos);  // lists the columns
  }
  EXPECT_THROW(r.value(3, "t"), std::out_of_range);
}

TEST(Recorder, RejectsMisSizedSamplesWithoutARaggedRow) {
  Recorder r(layout(), 0);
  record_row(r, 0.0);
  const Eigen::VectorXd x = Eigen::Vector2d(0, 0), y = Eigen::Vector2d(0, 0), one = Eigen::VectorXd::Zero(1);
  RecordedSample s{0.1, &x, &y, &one, &one, &one, &one, &one, &x};
  try {
    r.record(s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("measurements"), std::string::npos) << e.what();
  }
  EXPECT_EQ(r.samples(), 1);
  for (const std::string& n : r.column_names()) EXPECT_EQ(r.column(n).size(), 1) << n;
  s.measurements = &one;
  s.estimate = nullptr;
  EXPECT_THROW(r.record(s), std::invalid_argument);
}

TEST(Recorder, WritesCsvWithHeaderAndExactNumbers) {
  Recorder r(layout(), 4);
  for (int k = 0; k < 4; ++k) record_row(r, 0.1 * k);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("flexlab_recorder_test_" + std::to_string(::getpid()) + ".csv")).string();
  r.write_csv(path);
  std::ifstream f(path);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "t,true.v,true.x,y.x,ref.0,cmd.0,dist.0,tau.0,ctrl.e,est.v,est.x");
  std::vector<std::string> lines;
  for (std::string line; std::getline(f, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u);
  // Every value reads back bit-for-bit.
  for (std::size_t row = 0; row < lines.size(); ++row) {
    std::stringstream ss(lines[row]);
    std::string cell;
    std::size_t col = 0;
    while (std::getline(ss, cell, ',')) {
      EXPECT_EQ(std::stod(cell), r.value(static_cast<long>(row), r.column_names()[col])) << cell;
      ++col;
    }
    EXPECT_EQ(col, r.column_names().size());
  }
  EXPECT_NE(lines[0].find("0.3333333333333333"), std::string::npos) << lines[0];
  std::remove(path.c_str());
  EXPECT_THROW(r.write_csv("/nonexistent-dir/x.csv"), std::runtime_error);
}

TEST(Recorder, OptionalGroupsMayBeEmpty) {
  RecorderLayout l;
  l.measurements = {"q"};
  l.num_actuators = 1;
  Recorder r(l, 1);
  EXPECT_EQ(r.column_names(), (std::vector<std::string>{"t", "y.q", "cmd.0", "dist.0", "tau.0"}));
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(1), none;
  RecordedSample s{0.0, nullptr, &one, &none, &one, &one, &one, &none, nullptr};
  r.record(s);
  EXPECT_EQ(r.samples(), 1);
}

}  // namespace test_recorder
}  // namespace flexlab
