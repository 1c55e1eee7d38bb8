// The reference a scenario tracks (scenario.hpp).
#include "mpc/sim/scenario.hpp"

namespace mpc {

std::unique_ptr<Reference> make_scenario_reference(const Scenario& scenario) {
  return make_reference(scenario.reference, scenario.robot->state_names, scenario.robot->input_names,
                        scenario.plant->operating_input(), scenario.source_dir);
}

}  // namespace mpc
