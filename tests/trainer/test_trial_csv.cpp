// Trial CSV reader and writer: the contract of docs/DESIGN.md section 2, one test per error class.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <system_error>
#include <sys/stat.h>

#include "trial_csv.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

// A per-process scratch directory (concurrent runs do not collide), removed at exit.
fs::path csv_scratch_dir() {
  static const hgp_test::TempDir dir("hgp_test_trial_csv");
  return dir.path;
}

std::string write_text(const std::string& name, const std::string& text) {
  const fs::path path = csv_scratch_dir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

// Reads `text` and expects failure; returns the error message.
std::string read_error(const std::string& name, const std::string& text) {
  const std::string path = write_text(name, text);
  hgp::TrialSet set;
  std::string error;
  INFO("file: " << text);
  REQUIRE_FALSE(hgp::read_trial_csv(path, &set, &error));
  CHECK(set.trials.empty());
  CHECK(error.find('\n') == std::string::npos);  // one line
  CHECK(error.rfind(path, 0) == 0);              // starts with the file name
  return error;
}

const char* kHeader = "trial,t,x0,x1,u0\n";

}  // namespace

TEST_CASE("trial csv: reads a well-formed file", "[trainer][io]") {
  const std::string path = write_text("good.csv",
                                      "trial,t,x0,x1,u0,f0\n"
                                      "7,0,1.5,-2,0.25,10\n"
                                      "7,1,1.6,-1.9,0.5,11\n"
                                      "7,2,1.7,-1.8,0.75,12\n"
                                      "3,0, 2 ,+3e-1,1e2,13\r\n"
                                      "3,1,2.1,0.31,-1E-2,14\n"
                                      "\n");
  hgp::TrialSet set;
  std::string error;
  REQUIRE(hgp::read_trial_csv(path, &set, &error));
  CHECK(set.n_x == 2);
  CHECK(set.n_u == 1);
  CHECK(set.n_f == 1);
  REQUIRE(set.trials.size() == 2);
  CHECK(set.total_steps() == 5);
  CHECK(set.trials[0].id == 7);
  CHECK(set.trials[1].id == 3);
  CHECK(set.trials[0].steps() == 3);
  CHECK(set.trials[0].X(2, 1) == -1.8);
  CHECK(set.trials[0].U(1, 0) == 0.5);
  CHECK(set.trials[0].F(2, 0) == 12.0);
  CHECK(set.trials[1].X(0, 0) == 2.0);
  CHECK(set.trials[1].X(0, 1) == 0.3);
  CHECK(set.trials[1].U(0, 0) == 100.0);
  CHECK(set.trials[1].U(1, 0) == -0.01);
}

TEST_CASE("trial csv: features are optional", "[trainer][io]") {
  const std::string path = write_text("nofeatures.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,4,5,6\n");
  hgp::TrialSet set;
  std::string error;
  REQUIRE(hgp::read_trial_csv(path, &set, &error));
  CHECK(set.n_f == 0);
  CHECK(set.trials[0].F.cols() == 0);
  CHECK(set.trials[0].F.rows() == 2);
}

TEST_CASE("trial csv: write then read round-trips every double exactly", "[trainer][io]") {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  hgp::TrialSet set;
  set.n_x = 4;
  set.n_u = 2;
  set.n_f = 3;
  for (int i = 0; i < 3; ++i) {
    hgp::Trial trial;
    trial.id = 10 - 3 * i;  // not sorted: file order must be kept
    const int steps = 5 + i;
    trial.X.resize(steps, set.n_x);
    trial.U.resize(steps, set.n_u);
    trial.F.resize(steps, set.n_f);
    for (auto* m : {&trial.X, &trial.U, &trial.F})
      for (Eigen::Index k = 0; k < m->size(); ++k)
        m->data()[k] = uniform(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20);
    set.trials.push_back(trial);
  }
  // Awkward values: the smallest subnormal, the largest double, negative zero, 0.1.
  set.trials[0].X(0, 0) = std::numeric_limits<double>::denorm_min();
  set.trials[0].X(0, 1) = std::numeric_limits<double>::max();
  set.trials[0].X(0, 2) = -0.0;
  set.trials[0].X(0, 3) = 0.1;

  const std::string path = (csv_scratch_dir() / "roundtrip.csv").string();
  std::string error;
  REQUIRE(hgp::write_trial_csv(path, set, &error));
  hgp::TrialSet back;
  REQUIRE(hgp::read_trial_csv(path, &back, &error));
  REQUIRE(back.n_x == set.n_x);
  REQUIRE(back.n_u == set.n_u);
  REQUIRE(back.n_f == set.n_f);
  REQUIRE(back.trials.size() == set.trials.size());
  for (size_t i = 0; i < set.trials.size(); ++i) {
    CHECK(back.trials[i].id == set.trials[i].id);
    CHECK(back.trials[i].X == set.trials[i].X);
    CHECK(back.trials[i].U == set.trials[i].U);
    CHECK(back.trials[i].F == set.trials[i].F);
  }
  CHECK(std::signbit(back.trials[0].X(0, 2)));
}

TEST_CASE("trial csv: writer rejects an inconsistent set", "[trainer][io]") {
  hgp::TrialSet set;
  set.n_x = 2;
  set.n_u = 1;
  hgp::Trial trial;
  trial.X = Eigen::MatrixXd::Zero(3, 2);
  trial.U = Eigen::MatrixXd::Zero(2, 1);  // wrong number of rows
  set.trials.push_back(trial);
  std::string error;
  CHECK_FALSE(hgp::write_trial_csv((csv_scratch_dir() / "bad_write.csv").string(), set, &error));
  CHECK(error.find("shapes") != std::string::npos);

  set.trials[0].U = Eigen::MatrixXd::Zero(3, 1);
  set.trials[0].X(1, 1) = std::nan("");
  CHECK_FALSE(hgp::write_trial_csv((csv_scratch_dir() / "bad_write.csv").string(), set, &error));
  CHECK(error.find("NaN") != std::string::npos);
}

TEST_CASE("trial csv: empty file and missing file", "[trainer][io]") {
  CHECK_THAT(read_error("empty.csv", ""), Catch::Contains("empty file"));
  CHECK_THAT(read_error("header_only.csv", kHeader), Catch::Contains("no data rows"));
  hgp::TrialSet set;
  std::string error;
  CHECK_FALSE(hgp::read_trial_csv((csv_scratch_dir() / "does_not_exist.csv").string(), &set, &error));
  CHECK_THAT(error, Catch::Contains("cannot open"));
}

TEST_CASE("trial csv: missing column", "[trainer][io]") {
  const std::string error = read_error("missing.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,4,5\n");
  CHECK_THAT(error, Catch::EndsWith(":3:5: missing column \"u0\": row has 4 fields, header has 5"));
}

TEST_CASE("trial csv: extra column", "[trainer][io]") {
  const std::string error = read_error("extra.csv", std::string(kHeader) + "0,0,1,2,3,99\n0,1,4,5,6\n");
  CHECK_THAT(error, Catch::EndsWith(":2:6: extra column: row has 6 fields, header has 5"));
  // A trailing comma is an extra (empty) column too.
  CHECK_THAT(read_error("trailing_comma.csv", std::string(kHeader) + "0,0,1,2,3,\n"),
             Catch::Contains(":2:6: extra column"));
}

TEST_CASE("trial csv: malformed header", "[trainer][io]") {
  CHECK_THAT(read_error("h1.csv", "t,trial,x0,u0\n0,0,1,2\n"), Catch::Contains(":1:1: header must start with \"trial\""));
  CHECK_THAT(read_error("h2.csv", "trial,time,x0,u0\n0,0,1,2\n"), Catch::Contains(":1:2: second header column"));
  CHECK_THAT(read_error("h3.csv", "trial,t,x0,x2,u0\n0,0,1,2,3\n"),
             Catch::Contains(":1:4: column \"x2\" where \"x1\" was expected"));
  CHECK_THAT(read_error("h4.csv", "trial,t,x0,x0,u0\n0,0,1,2,3\n"),
             Catch::Contains(":1:4: column \"x0\" where \"x1\" was expected"));
  CHECK_THAT(read_error("h5.csv", "trial,t,x1,u0\n0,0,1,2\n"), Catch::Contains(":1:3: column \"x1\" where \"x0\""));
  CHECK_THAT(read_error("h6.csv", "trial,t,x0,u0,y0\n0,0,1,2,3\n"), Catch::Contains(":1:5: unknown column name \"y0\""));
  CHECK_THAT(read_error("h7.csv", "trial,t,x0,u0,x1\n0,0,1,2,3\n"), Catch::Contains(":1:5: column \"x1\" out of order"));
  CHECK_THAT(read_error("h8.csv", "trial,t,u0,x0\n0,0,1,2\n"), Catch::Contains(":1:4: column \"x0\" out of order"));
  CHECK_THAT(read_error("h9.csv", "trial,t,x0,f0\n0,0,1,2\n"), Catch::Contains(":1: header has no u columns"));
  CHECK_THAT(read_error("h10.csv", "trial,t,x00,u0\n0,0,1,2\n"), Catch::Contains(":1:3: unknown column name \"x00\""));
  CHECK_THAT(read_error("h11.csv", "trial,t,x0,u0,f0,f1,u1\n0,0,1,2,3,4,5\n"),
             Catch::Contains(":1:7: column \"u1\" out of order"));
}

TEST_CASE("trial csv: non-numeric field", "[trainer][io]") {
  CHECK_THAT(read_error("nonnum.csv", std::string(kHeader) + "0,0,1,abc,3\n0,1,4,5,6\n"),
             Catch::EndsWith(":2:4: non-numeric value \"abc\" in column \"x1\""));
  CHECK_THAT(read_error("empty_field.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,4,,6\n"),
             Catch::EndsWith(":3:4: non-numeric value \"\" in column \"x1\""));
  CHECK_THAT(read_error("decimal_comma.csv", "trial,t,x0,u0\n0,0,1.5 2,3\n"),
             Catch::Contains(":2:3: non-numeric value \"1.5 2\""));
  CHECK_THAT(read_error("bad_trial.csv", std::string(kHeader) + "a,0,1,2,3\n"),
             Catch::Contains(":2:1: trial id must be an integer"));
  CHECK_THAT(read_error("bad_t.csv", std::string(kHeader) + "0,0.5,1,2,3\n"),
             Catch::Contains(":2:2: t must be an integer"));
}

TEST_CASE("trial csv: NaN and Inf are rejected", "[trainer][io]") {
  for (const char* bad : {"nan", "NaN", "inf", "-Inf", "infinity", "1e400"}) {
    INFO(bad);
    CHECK_THAT(read_error("nonfinite.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,4,5," + bad + "\n"),
               Catch::Contains(":3:5: NaN or Inf value"));
  }
}

TEST_CASE("trial csv: gap or disorder in t", "[trainer][io]") {
  CHECK_THAT(read_error("gap.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,1,2,3\n0,3,1,2,3\n"),
             Catch::EndsWith(":4:2: t = 3 in trial 0 where t = 2 was expected (t must run 0,1,2,... within a trial)"));
  CHECK_THAT(read_error("disorder.csv", std::string(kHeader) + "0,1,1,2,3\n0,0,1,2,3\n"),
             Catch::Contains(":2:2: t = 1 in trial 0 where t = 0 was expected"));
  CHECK_THAT(read_error("repeat.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,1,2,3\n0,1,1,2,3\n"),
             Catch::Contains(":4:2: t = 1 in trial 0 where t = 2"));
  CHECK_THAT(read_error("second_trial.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,1,2,3\n1,1,1,2,3\n"),
             Catch::Contains(":4:2: t = 1 in trial 1 where t = 0"));
}

TEST_CASE("trial csv: interleaved trials", "[trainer][io]") {
  CHECK_THAT(read_error("interleaved.csv",
                        std::string(kHeader) + "0,0,1,2,3\n0,1,1,2,3\n1,0,1,2,3\n1,1,1,2,3\n0,2,1,2,3\n"),
             Catch::EndsWith(":6:1: trial 0 appears again after another trial (its rows ended at line 3); "
                             "rows must be grouped by trial"));
}

TEST_CASE("trial csv: a trial shorter than 2 steps", "[trainer][io]") {
  CHECK_THAT(read_error("short_middle.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,1,2,3\n1,0,1,2,3\n2,0,1,2,3\n"),
             Catch::EndsWith(":4:1: trial 1 has 1 step; at least 2 are required"));
  CHECK_THAT(read_error("short_last.csv", std::string(kHeader) + "0,0,1,2,3\n0,1,1,2,3\n5,0,1,2,3\n"),
             Catch::EndsWith(":4:1: trial 5 has 1 step; at least 2 are required"));
}

TEST_CASE("trial csv: blank line between rows", "[trainer][io]") {
  CHECK_THAT(read_error("blank.csv", std::string(kHeader) + "0,0,1,2,3\n\n0,1,1,2,3\n"),
             Catch::Contains(":3: blank line between data rows"));
}

// ---- Issue 16: dimensions over the model format's caps, huge values, raw bytes ----

TEST_CASE("trial csv: more columns than the model format allows are refused on the header", "[trainer][io]") {
  // 47f312b: 10^6 columns died of std::bad_alloc, 5,000 ran for minutes; 65 x columns were read.
  std::string wide = "trial,t";
  for (int i = 0; i < 1000000; ++i) wide += ",x" + std::to_string(i);
  wide += ",u0\n";
  std::string row = "0,0";
  for (int i = 0; i < 1000001; ++i) row += ",0";
  std::string text = wide;
  for (int t = 0; t < 2; ++t) text += "0," + std::to_string(t) + row.substr(3) + "\n";
  CHECK_THAT(read_error("million.csv", text),
             Catch::Contains("header has 1000003 columns, more than the 194") &&
                 Catch::Contains("at most 64 x, 32 u and 96 f columns"));
  std::string x65 = "trial,t";
  for (int i = 0; i < 65; ++i) x65 += ",x" + std::to_string(i);
  x65 += ",u0\n0,0";
  for (int i = 0; i < 66; ++i) x65 += ",0";
  CHECK_THAT(read_error("x65.csv", x65 + "\n"),
             Catch::Contains("header has 65 x columns, more than 64 (HGP_MAX_STATE_DIM"));
}

TEST_CASE("trial csv: a value beyond 1e12 is read but refused for training, naming where", "[trainer][io]") {
  // 47f312b trained on 1e300 and failed later with "gp builder: lengthscale not positive".
  hgp::TrialSet set;
  std::string error;
  REQUIRE(hgp::read_trial_csv(write_text("huge.csv", std::string(kHeader) + "3,0,0,0,0\n3,1,0,-1e300,0\n"), &set, &error));
  CHECK_FALSE(hgp::check_trainable_values(set, &error));
  CHECK(error == "trial 3, t = 1: x1 = -1e+300 outside [-1e12, 1e12] (kMaxTrainableValue)");
  REQUIRE(hgp::read_trial_csv(write_text("edge.csv", std::string(kHeader) + "0,0,1e12,-1e12,0\n0,1,0,0,0\n"), &set, &error));
  CHECK(hgp::check_trainable_values(set, &error));
}

TEST_CASE("trial csv: bytes outside printable ASCII are escaped in messages", "[trainer][io]") {
  const std::string error = read_error("junk.csv", "trial,t,x0,\xff\xfe\x1b[2J\n0,0,0,0\n");
  CHECK_THAT(error, Catch::Contains("\\xff\\xfe\\x1b[2J"));
  for (char c : error) CHECK((static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f));
}

TEST_CASE("trial csv: a FIFO or device as the data file is refused at once", "[trainer][io]") {
  const fs::path fifo = csv_scratch_dir() / "data.fifo";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  hgp::TrialSet set;
  std::string error;
  CHECK_FALSE(hgp::read_trial_csv(fifo.string(), &set, &error));
  CHECK_THAT(error, Catch::Contains("is a FIFO, not a regular file"));
  CHECK_FALSE(hgp::read_trial_csv("/dev/zero", &set, &error));
  CHECK_THAT(error, Catch::Contains("is a character device"));
}
