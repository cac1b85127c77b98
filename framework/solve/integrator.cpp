#include "framework/solve/integrator.hpp"

#include <stdexcept>

namespace blocksim {

nlohmann::json SolverStats::to_json() const {
  nlohmann::json j = {{"steps", steps},
                      {"rhs_evals", rhs_evals + rhs_evals_jac},
                      {"rhs_evals_method", rhs_evals},
                      {"rhs_evals_jacobian", rhs_evals_jac},
                      {"jac_evals", jac_evals},
                      {"newton_iters", newton_iters},
                      {"nonlinear_conv_fails", nonlin_conv_fails},
                      {"error_test_fails", err_test_fails},
                      {"restarts", restarts},
                      {"last_step", last_step}};
  if (!jacobian.empty()) {
    j["jacobian"] = jacobian;
    j["linear_solver"] = linear_solver;
    if (jacobian_nnz > 0) j["jacobian_nnz"] = jacobian_nnz;
    if (jacobian == "analytic") j["jacobian_block_evals"] = jacobian_block_evals;
    j["linear_setups"] = linear_setups;
  }
  if (time_rhs_s >= 0)
    j["profile"] = {{"rhs_s", time_rhs_s},
                    {"jacobian_s", time_jacobian_s},
                    {"linear_setup_s", time_linear_setup_s},
                    {"linear_solve_s", time_linear_solve_s},
                    {"zero_crossings_s", time_roots_s}};
  return j;
}

std::unique_ptr<Integrator> make_integrator(const SolverSettings& s, OdeSystem& sys) {
  if (s.method == "bdf" || s.method == "adams") return make_cvode_integrator(s, sys);
  if (s.method == "dirk" || s.method == "erk") return make_arkode_integrator(s, sys);
  if (s.method == "rk4" || s.method == "euler") return make_fixed_step_integrator(s, sys);
  throw std::invalid_argument("unknown solver \"" + s.method + "\"");
}

}  // namespace blocksim
