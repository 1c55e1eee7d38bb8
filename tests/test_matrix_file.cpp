// Model matrices from files: the Octave-written DC motor (.mat v4, v5, v7), .mat files written
// and read back (v5, v7.3), Matrix Market (array, coordinate, symmetric) and CSV files of the
// same matrix, and bad files refused with messages naming the file and line.
// The data in tests/data/models/ and the Octave commands that wrote it: README.txt there.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/model/matrix_file.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using mpc::test::TempDir;

namespace {

namespace fs = std::filesystem;

std::string data(const std::string& name) { return mpc::test::source_path("tests/data/models/" + name); }

/// The DC motor as the Octave script computes it, from the same decimal inputs.
struct DcMotor {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3), B = Eigen::MatrixXd::Zero(3, 1), C = Eigen::MatrixXd::Zero(1, 3),
                  D = Eigen::MatrixXd::Zero(1, 1);
  DcMotor() {
    const double J = 0.01, b = 0.1, K = 0.01, R = 1, L = 0.5;
    A(0, 1) = 1;
    A(1, 1) = -b / J;
    A(1, 2) = K / J;
    A(2, 1) = -K / L;
    A(2, 2) = -R / L;
    B(2, 0) = 1 / L;
    C(0, 0) = 1;
  }
};

/// Same size and the same bits (so -0 and 0 differ, NaN equals NaN).
bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

/// where() and message of the InputError `f` throws ({"", ""} if it throws none).
template <class F>
std::pair<std::string, std::string> error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return {e.where(), e.what()};
  }
  return {"", ""};
}

}  // namespace

TEST_CASE("the Octave DC motor .mat files read back to the model's matrices", "[matrix_file][mat]") {
  const DcMotor motor;
  for (const char* file : {"dc_motor.mat", "dc_motor_v7.mat", "dc_motor_v4.mat"}) {
    INFO(file);
    const MatFileContents mat = load_mat_file(data(file), "model.file");
    CHECK(mat.skipped.empty());
    REQUIRE(mat.matrices.count("A") == 1);
    CHECK(mat.matrices.at("A") == motor.A);  // exact: the same IEEE divisions
    CHECK(mat.get("B", file, "model.B") == motor.B);
    CHECK(mat.get("C", file, "model.C") == motor.C);
    CHECK(mat.get("D", file, "model.D") == motor.D);
  }
  const auto v7 = read_mat_file(data("dc_motor_v7.mat"), "model.file");
  CHECK(v7.size() == 5);
  REQUIRE(v7.at("Ts").rows() == 1);
  REQUIRE(v7.at("Ts").cols() == 1);
  CHECK(v7.at("Ts")(0, 0) == 0.01);
}

TEST_CASE("a .mat file's other variables are skipped and named in messages", "[matrix_file][mat]") {
  const MatFileContents mat = load_mat_file(data("dc_motor_mixed.mat"), "model.file");
  CHECK(mat.matrices.at("A") == DcMotor().A);
  CHECK(mat.matrices.at("n") == (Eigen::MatrixXd(2, 2) << 1, 2, 3, 4).finished());  // int32, converted
  CHECK(mat.matrices.at("s") == (Eigen::MatrixXd(1, 2) << 0.5, -1.5).finished());   // single, converted
  CHECK(mat.matrices.at("E").size() == 0);                                          // []
  CHECK(mat.matrices.size() == 4);
  const std::map<std::string, std::string> skipped = {{"S", "sparse 2x2"},     {"T", "3-D double 2x2x2"},
                                                      {"flag", "logical 1x1"}, {"info", "struct 1x1"},
                                                      {"name", "char 1x8"},    {"z", "complex double 1x2"}};
  CHECK(mat.skipped == skipped);
  const auto [where, msg] = error_of([&] { mat.get("name", "dc_motor_mixed.mat", "model.B"); });
  CHECK(where == "model.B");
  CHECK(msg ==
        "model.B: dc_motor_mixed.mat has no numeric matrix 'name': 'name' is char 1x8 (it has A, E, n, s; "
        "skipped: S (sparse 2x2), T (3-D double 2x2x2), flag (logical 1x1), info (struct 1x1), name (char "
        "1x8), z (complex double 1x2))");
  CHECK_THAT(error_of([&] { load_mat_file(data("dc_motor.mat"), "").get("Ts", "dc_motor.mat", "model.dt"); }).second,
             Catch::Contains("dc_motor.mat has no numeric matrix 'Ts' (it has A, B, C, D)"));
}

TEST_CASE("write_mat_file writes v5 and v7.3 files that read back bit for bit", "[matrix_file][mat]") {
  TempDir dir("mpcstudio_matrix_file");
  Eigen::MatrixXd A(3, 2);
  A << 0.1, -1e-300, 1e300, std::acos(-1.0), -0.0, 1.0 / 3;
  const std::map<std::string, Eigen::MatrixXd> vars = {{"A", A},
                                                       {"Ts", Eigen::MatrixXd::Constant(1, 1, 0.01)},
                                                       {"row_4", Eigen::MatrixXd::Constant(1, 4, -2.5)},
                                                       {"empty", Eigen::MatrixXd(0, 0)}};
  for (MatFileVersion version : {MatFileVersion::v5, MatFileVersion::v73}) {
    const bool v73 = version == MatFileVersion::v73;
    INFO((v73 ? "v7.3" : "v5"));
    const std::string path = dir.file(v73 ? "out73.mat" : "out.mat");
    dir.write(v73 ? "out73.mat" : "out.mat", "an older file, replaced as a whole");
    write_mat_file(path, vars, version);
    const auto back = read_mat_file(path, "model.file");
    REQUIRE(back.size() == vars.size());
    for (const auto& [name, M] : vars) {
      INFO(name);
      REQUIRE(back.count(name) == 1);
      CHECK(same_bits(back.at(name), M));
    }
  }
  // Only the two files: no temporary left beside them.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path)) files += e.is_regular_file() ? 1 : 0;
  CHECK(files == 2);
  const auto [where, msg] = error_of([&] { write_mat_file(dir.file("bad.mat"), {{"1x", A}}); });
  CHECK(where == dir.file("bad.mat"));
  CHECK_THAT(msg, Catch::Contains("'1x' is not a MATLAB variable name"));
  CHECK_FALSE(fs::exists(dir.file("bad.mat")));
  CHECK(error_of([&] { write_mat_file(dir.file("no/such/folder/x.mat"), vars); }).first ==
        dir.file("no/such/folder/x.mat"));
}

TEST_CASE("Matrix Market array, coordinate and symmetric files and CSV read to the same matrix",
          "[matrix_file][mtx][csv]") {
  const Eigen::MatrixXd A = DcMotor().A;
  CHECK(read_matrix_file(data("dc_motor_A.mtx"), "model.A") == A);
  CHECK(read_matrix_file(data("dc_motor_A.csv"), "model.A") == A);

  TempDir dir("mpcstudio_matrix_file");
  // Coordinate, general: the nonzeros in any order, a comment and a blank line among them; an
  // integer field.
  CHECK(read_matrix_file(dir.write("A_coo.mtx",
                                   "%%MatrixMarket matrix coordinate real general\n% A\n3 3 5\n"
                                   "3 3 -2\n1 2 1\n\n2 2 -10\n% the coupling\n3 2 -0.02\n2 3 1\n"),
                         "model.A") == A);
  CHECK(read_matrix_file(dir.write("I.MTX", "%%MatrixMarket matrix coordinate integer general\n2 2 2\n1 1 1\n2 2 1\n"),
                         "model.C") == Eigen::MatrixXd::Identity(2, 2));
  // Symmetric: S = A + A', stored as the lower triangle, the upper one or a mix; and as a
  // symmetric array (the lower triangle column by column).
  const Eigen::MatrixXd S = A + A.transpose();
  const std::string sym = "%%MatrixMarket matrix coordinate real symmetric\n3 3 4\n";
  CHECK(read_matrix_file(dir.write("lower.mtx", sym + "2 1 1\n2 2 -20\n3 2 0.98\n3 3 -4\n"), "model.Q") == S);
  CHECK(read_matrix_file(dir.write("upper.mtx", sym + "1 2 1\n2 2 -20\n2 3 0.98\n3 3 -4\n"), "model.Q") == S);
  CHECK(read_matrix_file(dir.write("mixed.mtx", sym + "3 3 -4\n1 2 1\n3 2 0.98\n2 2 -20\n"), "model.Q") == S);
  CHECK(read_matrix_file(
            dir.write("sym_array.mtx", "%%MatrixMarket matrix array real symmetric\n3 3\n0\n1\n0\n-20\n0.98\n-4\n"),
            "model.Q") == S);
  // CSV: spaces and tabs around numbers, CRLF, '+' signs, exponents, comments anywhere.
  CHECK(read_matrix_file(dir.write("A.csv", "# A\r\n0,1 ,0\r\n\r\n  0 ,\t-1e1, +1\r\n# last row\r\n0,-2e-2,-2.0\r\n"),
                         "model.A") == A);
  CHECK(read_matrix_file(dir.write("b.csv", "0\n0\n2\n"), "model.B") == DcMotor().B);
}

TEST_CASE("bad matrix files are InputErrors with the caller's key, the file and the line",
          "[matrix_file][mtx][csv][bad-input]") {
  TempDir dir("mpcstudio_matrix_file");
  struct Case {
    const char* name;
    std::string text;
    std::string message;  // after "model.A: <path>"
  };
  const std::string co = "%%MatrixMarket matrix coordinate real general\n";
  const Case cases[] = {
      {"A.csv", "0, 1, 0\n0, -10, 1\n0, nan, -2\n", ":3: column 2: 'nan' is not a finite number"},
      {"A.csv", "0, 1, 0\n0, -inf, 1\n", ":2: column 2: '-inf' is not a finite number"},
      {"A.csv", "# A\n0, 1, 0\n0, -10\n0, -0.02, -2\n",
       ":3: expected 3 numbers (as line 2), got 2: every row needs the same length"},
      {"A.csv", "0, 1, 0,\n", ":1: column 4: empty field"},
      {"A.csv", "angle, velocity, current\n0, 1, 0\n",
       ":1: column 1: 'angle' is not a number (a header row of names is not allowed; start it with '#')"},
      {"A.csv", "0 1 0\n", ":1: column 1: '0 1 0' is not a number (separate numbers with commas)"},
      {"A.csv", "# only a comment\n\n", ": no rows of numbers"},
      {"A.mtx", co + "3 3 1\n4 1 5\n", ":3: row index 4 out of range 1..3"},
      {"A.mtx", co + "3 3 1\n1 x 5\n", ":3: column index 'x' is not an integer"},
      {"A.mtx", co + "3 3 2\n1 1 5\n1 1 6\n", ":4: duplicate entry (1, 1), also on line 3"},
      {"A.mtx", "%%MatrixMarket matrix coordinate real symmetric\n3 3 2\n2 1 5\n1 2 5\n",
       ":4: duplicate entry (2, 1), also on line 3 (a 'symmetric' file stores one triangle"},
      {"A.mtx", co + "3 3 1\n1 1 nan\n", ":3: value is NaN"},
      {"A.mtx", "%%MatrixMarket matrix array real general\n2 1\n1\ninf\n", ":4: value 'inf' is not finite"},
      {"A.mtx", "%%MatrixMarket matrix coordinate complex general\n1 1 1\n1 1 1 0\n",
       ":1: field 'complex' is not supported"},
      {"A.mtx", "%%MatrixMarket matrix array real general\n2 3\n1\n2\n",
       ":5: unexpected end of file: expected 6 entries, got 2 (the size line, line 2, declares 2 x 3)"},
  };
  for (const Case& c : cases) {
    INFO(c.name << ":\n" << c.text);
    const std::string path = dir.write(c.name, c.text);
    const auto [where, msg] = error_of([&] { read_matrix_file(path, "model.A"); });
    CHECK(where == "model.A");
    CHECK_THAT(msg, Catch::StartsWith("model.A: " + path + c.message));
  }
  // Missing files and unknown kinds.
  for (const char* name : {"missing.csv", "missing.mtx"}) {
    const auto [where, msg] = error_of([&] { read_matrix_file(dir.file(name), "model.B"); });
    CHECK(where == "model.B");
    CHECK_THAT(msg, Catch::Contains(dir.file(name) + ": cannot open: No such file or directory"));
  }
  CHECK_THAT(error_of([&] { read_matrix_file(dir.write("A.txt", "1\n"), "model.A"); }).second,
             Catch::Contains("A.txt: unknown kind of matrix file '.txt' (expected .mtx for Matrix Market or .csv"));
}

TEST_CASE("a huge declared Matrix Market size in a small file is refused fast", "[matrix_file][mtx][bad-input]") {
  TempDir dir("mpcstudio_matrix_file");
  const auto start = std::chrono::steady_clock::now();
  // Beyond the dense limit: refused at the size line.
  const std::string big = dir.write("big.mtx", "%%MatrixMarket matrix array real general\n100000 100000\n1\n");
  CHECK(fs::file_size(big) < 60);
  CHECK(error_of([&] { read_matrix_file(big, "model.A"); }).second ==
        "model.A: " + big + ":2: size line: 100000 x 100000 is too large (at most 100000000 entries)");
  // Within the dense limit (800 MB of doubles) but more values than the file has lines: not
  // allocated, refused at the end of the file.
  const std::string within = dir.write("within.mtx", "%%MatrixMarket matrix array real general\n10000 10000\n1\n");
  CHECK_THAT(error_of([&] { read_matrix_file(within, "model.A"); }).second,
             Catch::StartsWith("model.A: " + within + ":4: unexpected end of file: expected 100000000 entries, got 1"));
  const std::string coo = dir.write("coo.mtx", "%%MatrixMarket matrix coordinate real general\n9999 9999 99980001\n");
  CHECK_THAT(error_of([&] { read_matrix_file(coo, "model.A"); }).second,
             Catch::Contains(":3: unexpected end of file: expected 99980001 entries, got 0"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(seconds < 0.5);
}

TEST_CASE("files that are not .mat files are refused with what they are", "[matrix_file][mat][bad-input]") {
  TempDir dir("mpcstudio_matrix_file");
  const std::string text = dir.write("A.mat", "0, 1, 0\n0, -10, 1\n");
  auto [where, msg] = error_of([&] { load_mat_file(text, "model.file"); });
  CHECK(where == "model.file");
  CHECK_THAT(msg, Catch::StartsWith("model.file: " + text + ": not a MATLAB/Octave .mat file (v4, v5, v7 or v7.3)"));
  const std::string hdf5 = dir.write("octave.mat", std::string("\x89HDF\r\n\x1a\n", 8) + std::string(600, '\0'));
  CHECK_THAT(error_of([&] { load_mat_file(hdf5, "model.file"); }).second,
             Catch::Contains(hdf5 + ": an HDF5 file but not a MATLAB v7.3 .mat file (Octave's 'save -hdf5' layout?)"));
  CHECK_THAT(error_of([&] { read_mat_file(dir.file("missing.mat"), "model.file"); }).second,
             Catch::Contains(dir.file("missing.mat") + ": cannot open: No such file or directory"));
  const std::string empty = dir.write("empty.mat", "");
  CHECK(error_of([&] { load_mat_file(empty, "model.file"); }) ==
        std::pair<std::string, std::string>{"model.file",
                                            "model.file: " + empty + ": empty file, not a MATLAB/Octave .mat file"});
}
