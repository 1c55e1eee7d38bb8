// Every reference kind evaluates r(t) and u_ref(t) without allocating (the simulator samples
// the window each control step).
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "alloc_counter.hpp"
#include "mpc/sim/reference.hpp"

using namespace mpc;

// GCC 12 reports a false -Wrestrict inside std::string's copy of a short literal once the
// configurations below are inlined (GCC bug 105329); the assignments are plain.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

TEST_CASE("Reference::state and sample_window allocate nothing, every kind", "[alloc][reference]") {
  const std::vector<std::string> names = {"x", "y", "z", "vx", "vy", "vz", "phi", "theta"};
  const std::string dir = std::filesystem::temp_directory_path().string();
  std::ofstream(dir + "/alloc_reference.csv") << "t,x,vz\n0,0,1\n1,1,2\n2,0,3\n";
  std::vector<ReferenceConfig> configs(8);
  configs[0].kind = "sine";
  configs[0].state = "x";
  configs[0].params = {{"amplitude", 1}, {"omega", 1}};
  configs[1].kind = "circle";
  configs[1].states = {"x", "y", "vx", "vy"};
  configs[1].params = {{"radius", 1}, {"period", 4}};
  configs[2].kind = "spiral";
  configs[2].states = {"x", "y", "z", "vx", "vy", "vz"};
  configs[2].params = {{"radius", 1}, {"omega", 1}, {"climb_rate", 0.1}};
  configs[3].kind = "out_and_back";
  configs[3].states = {"x", "y", "vx", "vy"};
  configs[3].params = {{"distance", 2}, {"speed", 1}, {"dwell", 1}};
  configs[4].kind = "racetrack";
  configs[4].states = {"x", "y", "vx", "vy"};
  configs[4].params = {{"speed", 2}, {"laps", 1.5}};
  configs[5].kind = "csv";
  configs[5].file = "alloc_reference.csv";
  configs[6].kind = "step";
  configs[6].state = "z";
  configs[6].params = {{"size", 1}};
  configs[7].kind = "constant";
  Eigen::VectorXd r(8);
  Eigen::MatrixXd X(8, 21), U(3, 20);
  for (const auto& c : configs) {
    const auto ref = make_reference(c, names, 3, dir);
    test::AllocationCounter count;
    for (double t = -1; t < 12; t += 0.01) ref->state(t, r);
    sample_window(*ref, 0.3, 0.05, X, U);
    CHECK(count.count() == 0);
    CHECK(r.allFinite());
  }
}
