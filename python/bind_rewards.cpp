// The Python bindings: rewards, bounds and the loss functions.
#include "bindings.hpp"

namespace ploss_py {

void bind_rewards(py::module_& m) {
  // ----------------------------------------------------------------------------------- rewards, bounds
  py::class_<EntropyTerms>(m, "EntropyTerms", "The three terms of the Boers particle entropy H.")
      .def_readonly("observation", &EntropyTerms::observation, "- sum_j w'_j ln O(z | x'_j).")
      .def_readonly("kernel", &EntropyTerms::kernel, "- sum_j w'_j ln sum_i w_i T(x'_j | x_i, a) (the O(N^2) part).")
      .def_readonly("evidence", &EntropyTerms::evidence, "ln sum_i w_i O(z | x'_i).")
      .def_property_readonly("value", &EntropyTerms::value, "H = observation + kernel + evidence.")
      .def("__repr__", [](const EntropyTerms& t) {
        return fmt::format("EntropyTerms(observation={}, kernel={}, evidence={}, value={})", t.observation, t.kernel,
                           t.evidence, t.value());
      });

  m.def(
      "particle_entropy",
      [](const FilterStep& step, const py::object& motion, const std::string& precision) {
        const AnyTransition t = to_transition(motion);
        check_step_motion(step, t, "particle_entropy");
        const KernelPrecision p = parse_precision(precision);
        py::gil_scoped_release nogil;
        return particle_entropy(step, t, p);
      },
      py::arg("step"), py::arg("motion"), py::arg("precision") = "double",
      "The Boers particle estimator of the posterior's differential entropy H (eq: differential_entropy); the reward "
      "is rho = -H. O(N^2); precision 'float' evaluates the kernel term in single precision (faster).");
  m.def(
      "particle_entropy_terms",
      [](const FilterStep& step, const py::object& motion, const std::string& precision) {
        const AnyTransition t = to_transition(motion);
        check_step_motion(step, t, "particle_entropy_terms");
        const KernelPrecision p = parse_precision(precision);
        py::gil_scoped_release nogil;
        return particle_entropy_terms(step, t, p);
      },
      py::arg("step"), py::arg("motion"), py::arg("precision") = "double", "The three terms of H (EntropyTerms).");
  m.def(
      "entropy_bounds",
      [](const FilterStep& step, const py::object& subset, const py::object& motion, const py::object& sensor,
         std::optional<double> log_max_transition, std::optional<double> log_max_observation) {
        const AnyTransition t = to_transition(motion);
        check_step_motion(step, t, "entropy_bounds");
        const std::vector<int> idx = to_indices(subset, "entropy_bounds: subset");
        std::optional<double> mx = log_max_transition, mz = log_max_observation;
        if (!mx) mx = t.max_log_pdf();
        if (!mz && !sensor.is_none()) mz = to_observation(sensor).max_log_pdf();
        if (!mx) throw Error("entropy_bounds: the motion model has no max_log_pdf(); give log_max_transition");
        if (!mz) throw Error("entropy_bounds: give a sensor with max_log_pdf() or log_max_observation");
        py::gil_scoped_release nogil;
        const EntropyBounds b = entropy_bounds(step, std::span<const int>(idx), t, EntropyBoundParams{*mx, *mz});
        return std::make_pair(b.lower, b.upper);
      },
      py::arg("step"), py::arg("subset"), py::arg("motion"), py::arg("sensor") = py::none(), py::kw_only(),
      py::arg("log_max_transition") = py::none(), py::arg("log_max_observation") = py::none(),
      "Analytical bounds (H_low, H_up) on the particle entropy H of the step from the particle subset `subset` "
      "(distinct indices in [0, N)): H_low <= H <= H_up with probability one, O(nN). ln sup T and ln sup O come "
      "from the models' max_log_pdf() unless given.");

  // ----------------------------------------------------------------------------------- loss
  m.def("ploss_value", &ploss_value, py::arg("g"), py::arg("g_prime"), py::arg("g_simpl"), py::arg("g_simpl_prime"),
        "f_L (eq:plossExpr): the loss of one pair.");
  m.def("pbloss_value", &pbloss_value, py::arg("g_simpl"), py::arg("l"), py::arg("u"), py::arg("g_simpl_prime"),
        py::arg("l_prime"), py::arg("u_prime"), "f_Lbar (eq:pblossExpr): the online bound on the loss of one pair.");
  m.def("beta_bound", &beta_bound, py::arg("pbloss_tdf"), py::arg("alpha"),
        "beta(Delta) = min(1, P(Lbar > Delta) / (1 - alpha)^2 + 2 alpha - alpha^2).");
  m.def(
      "delta_star",
      [](const py::object& gs, const py::object& gsp) {
        const auto a = to_doubles(gs, "delta_star: g_simpl"), b = to_doubles(gsp, "delta_star: g_simpl_prime");
        return delta_star(a, b);
      },
      py::arg("g_simpl"), py::arg("g_simpl_prime"), "Delta* = |mean(g_simpl) - mean(g_simpl')|.");
  m.def(
      "tdf_curve",
      [](const py::object& loss, const py::object& loss_bound, double alpha, double step) {
        const auto l = to_doubles(loss, "tdf_curve: loss"), lb = to_doubles(loss_bound, "tdf_curve: loss_bound");
        const TdfCurve c = tdf_curve(l, lb, alpha, step);
        py::dict d;
        d["delta"] = values_numpy(c.delta);
        d["ploss_tdf"] = values_numpy(c.ploss_tdf);
        d["pbloss_tdf"] = values_numpy(c.pbloss_tdf);
        d["beta"] = values_numpy(c.beta);
        return d;
      },
      py::arg("loss"), py::arg("loss_bound"), py::arg("alpha"), py::arg("step"),
      "TDFs of L and Lbar and beta on the Delta grid 0, step, ...: a dict of arrays delta, ploss_tdf, pbloss_tdf, "
      "beta.");

}

}  // namespace ploss_py
