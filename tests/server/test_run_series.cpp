// RunSeries (server/run_series.h) against a brute-force reading of the same CSV: a
// short range comes back row for row; a long one as min/max per time bucket, each
// bucket's pair equal to the extremes of the rows in its time span (in the order they
// occur), NaN rows skipped, a peak one row wide kept; an unknown column is refused by
// its index. Then the route over a real scripted run: GET /api/runs/{id}/series equals
// the run's CSV (GET /api/runs/{id}?format=csv), and its refusals name the parameter.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "model/field_error.h"
#include "server/run_series.h"
#include "test_client.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_run_series {

// t = k ms, a = sin(2π·3 t) with a spike of +5 at row 4321, b = cos(…) and NaN for rows 2000 … 2999.
std::string write_csv(const std::filesystem::path& p, int rows) {
  std::ofstream f(p);
  f << "t,a,b,c\n";
  for (int k = 0; k < rows; ++k) {
    const double t = k * 1e-3, a = std::sin(2 * M_PI * 3 * t) + (k == 4321 ? 5.0 : 0.0);
    f << t << ',' << a << ',';
    if (k >= 2000 && k < 3000) f << "nan"; else f << std::cos(2 * M_PI * 3 * t);
    f << ',' << k << '\n';
  }
  return p.string();
}

struct Row { double t, a, b; };
std::vector<Row> brute(const std::string& file) {
  std::ifstream f(file);
  std::string line;
  std::getline(f, line);
  std::vector<Row> out;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string x;
    Row r{};
    std::getline(ss, x, ','); r.t = std::stod(x);
    std::getline(ss, x, ','); r.a = std::stod(x);
    std::getline(ss, x, ','); r.b = x == "nan" ? NAN : std::stod(x);
    out.push_back(r);
  }
  return out;
}

TEST(RunSeries, AShortRangeComesRowForRowAndALongOneAsItsEnvelope) {
  const auto dir = std::filesystem::temp_directory_path() / ("flexlab_series_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = write_csv(dir / "r.csv", 10000);
  const std::vector<Row> rows = brute(file);
  EXPECT_EQ(run_csv_columns(file), (std::vector<std::string>{"t", "a", "b", "c"}));

  // [1.0, 1.5] s holds 501 rows: every one, as written.
  RunSeriesRequest r;
  r.columns = {"b", "a"};  // any order
  r.from = 1.0;
  r.to = 1.5;
  r.points = 600;
  RunSeries s = read_run_series(file, r);
  ASSERT_FALSE(s.decimated);
  ASSERT_EQ(s.rows, 501u);
  ASSERT_EQ(s.t.size(), 501u);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const Row& w = rows[1000 + i];
    EXPECT_EQ(s.t[i], w.t);
    EXPECT_EQ(s.values[1][i], w.a);
    EXPECT_EQ(s.values[0][i], w.b);
  }

  // The whole run in 200 points: 100 buckets of 0.1 s; each pair is its bucket's extremes.
  r = {};
  r.columns = {"a", "b"};
  r.points = 200;
  s = read_run_series(file, r);
  ASSERT_TRUE(s.decimated);
  EXPECT_EQ(s.rows, 10000u);
  ASSERT_EQ(s.t.size(), 200u);
  const double t0 = 0, t1 = rows.back().t;
  for (std::size_t k = 0; k < 100; ++k) {
    double lo_a = INFINITY, hi_a = -INFINITY, lo_b = INFINITY, hi_b = -INFINITY, first = NAN, last = NAN;
    for (const Row& w : rows) {
      const std::size_t b = std::min<std::size_t>(99, static_cast<std::size_t>((w.t - t0) / (t1 - t0) * 100));
      if (b != k) continue;
      if (std::isnan(first)) first = w.t;
      last = w.t;
      lo_a = std::min(lo_a, w.a), hi_a = std::max(hi_a, w.a);
      if (!std::isnan(w.b)) lo_b = std::min(lo_b, w.b), hi_b = std::max(hi_b, w.b);
    }
    EXPECT_EQ(s.t[2 * k], first);
    EXPECT_EQ(s.t[2 * k + 1], last);
    EXPECT_EQ(std::min(s.values[0][2 * k], s.values[0][2 * k + 1]), lo_a) << "bucket " << k;
    EXPECT_EQ(std::max(s.values[0][2 * k], s.values[0][2 * k + 1]), hi_a) << "bucket " << k;
    if (lo_b == INFINITY) {  // rows 2000 … 2999: NaN only
      EXPECT_TRUE(std::isnan(s.values[1][2 * k]) && std::isnan(s.values[1][2 * k + 1])) << "bucket " << k;
    } else {
      EXPECT_EQ(std::min(s.values[1][2 * k], s.values[1][2 * k + 1]), lo_b) << "bucket " << k;
      EXPECT_EQ(std::max(s.values[1][2 * k], s.values[1][2 * k + 1]), hi_b) << "bucket " << k;
    }
  }
  // The one-row spike at t = 4.321 s is kept.
  EXPECT_EQ(*std::max_element(s.values[0].begin(), s.values[0].end()), rows[4321].a);

  // minus: the difference row by row, then its envelope (not the difference of two envelopes).
  r = {};
  r.columns = {"a"};
  r.minus = "c";  // c = the row's index
  r.points = 200;
  s = read_run_series(file, r);
  ASSERT_TRUE(s.decimated);
  for (std::size_t k = 0; k < 100; ++k) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (std::min<std::size_t>(99, static_cast<std::size_t>((rows[i].t - t0) / (t1 - t0) * 100)) != k) continue;
      lo = std::min(lo, rows[i].a - static_cast<double>(i)), hi = std::max(hi, rows[i].a - static_cast<double>(i));
    }
    EXPECT_EQ(std::min(s.values[0][2 * k], s.values[0][2 * k + 1]), lo) << "bucket " << k;
    EXPECT_EQ(std::max(s.values[0][2 * k], s.values[0][2 * k + 1]), hi) << "bucket " << k;
  }
  r.minus = "nope";
  try {
    read_run_series(file, r);
    ADD_FAILURE() << "an unknown minus column was accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field, "minus");
  }

  r.minus = "";
  r.columns = {"a", "nope"};
  try {
    read_run_series(file, r);
    ADD_FAILURE() << "an unknown column was accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field, "columns[1]");
  }
  std::filesystem::remove_all(dir);
}

TEST(RunSeries, TheRouteServesARunsCsvAndNamesWhatItRefuses) {
  const auto dir = std::filesystem::temp_directory_path() / ("flexlab_series_runs_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  ServerOptions o;
  o.results_dir = dir.string();
  TestServer s(o);
  std::ifstream config(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig3_2_lqr_step.json");
  const std::string experiment((std::istreambuf_iterator<char>(config)), std::istreambuf_iterator<char>());
  const Reply sub = request(s.port, http::verb::post, "/api/runs", experiment);
  ASSERT_EQ(sub.status, 202u) << sub.body;
  const std::string id = sub.json()["id"];
  json st;
  for (int i = 0; i < 600; ++i) {
    st = request(s.port, http::verb::get, "/api/runs/" + id).json();
    if (st["state"] == "done" || st["state"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(st["state"], "done") << st.dump();
  const std::string run = st["runs"][0];
  const json cols = request(s.port, http::verb::get, "/api/runs/" + id + "/columns?run=" + run).json();
  EXPECT_EQ(cols["columns"][0], "t");
  // Every row of true.q and tau.0 equals the CSV's.
  const std::string csv = request(s.port, http::verb::get, "/api/runs/" + id + "?format=csv&run=" + run).body;
  const auto path = dir / "copy.csv";
  std::ofstream(path) << csv;
  RunSeriesRequest r;
  r.columns = {"true.q", "tau.0"};
  r.points = 20000;
  const RunSeries want = read_run_series(path.string(), r);
  const Reply got = request(s.port, http::verb::get, "/api/runs/" + id + "/series?run=" + run + "&columns=true.q,tau.0&points=20000");
  ASSERT_EQ(got.status, 200u) << got.body;
  const json j = got.json();
  EXPECT_FALSE(j["decimated"]);
  ASSERT_EQ(j["t"].size(), want.t.size());
  ASSERT_GT(want.t.size(), 500u);
  for (std::size_t i = 0; i < want.t.size(); ++i) {
    EXPECT_EQ(j["t"][i].get<double>(), want.t[i]);
    EXPECT_EQ(j["values"][0][i].get<double>(), want.values[0][i]);
    EXPECT_EQ(j["values"][1][i].get<double>(), want.values[1][i]);
  }
  const auto field = [&](const std::string& q) {
    const Reply e = request(s.port, http::verb::get, "/api/runs/" + id + "/series?" + q);
    return std::to_string(e.status) + " " + e.json().value("field", "");
  };
  EXPECT_EQ(field("run=" + run + "&columns=true.q,nope"), "400 columns[1]");
  EXPECT_EQ(field("run=" + run + "&columns=true.q&points=1"), "400 points");
  EXPECT_EQ(field("run=" + run + "&columns=true.q&points=2.5"), "400 points");
  EXPECT_EQ(field("run=" + run + "&columns=true.q&from=2&to=1"), "400 to");
  EXPECT_EQ(field("run=" + run + "&columns=true.q&from=nan"), "400 from");
  EXPECT_EQ(field("run=" + run), "400 columns");
  std::string many = "true.q";
  for (int i = 0; i < 32; ++i) many += ",true.q";  // 33 names: one over the cap
  EXPECT_EQ(field("run=" + run + "&columns=" + many), "400 columns");
  EXPECT_EQ(field("run=" + run + "&columns=true.q&minus=nope"), "400 minus");
  EXPECT_EQ(field("run=../../etc&columns=t"), "404 run");
  EXPECT_EQ(field("run=" + run + "&columns=true.q&x=1"), "400 x");
  EXPECT_EQ(request(s.port, http::verb::get, "/api/runs/" + id + "/other").status, 404u);
  std::filesystem::remove_all(dir);
}

}  // namespace test_run_series
