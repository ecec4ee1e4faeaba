#include "plant_model.h"

#include <cmath>
#include <stdexcept>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "modeshaper/error.h"
#include "modeshaper/io/reader.h"
#include "modeshaper/models/plant_model.h"

namespace modeshaper::plant {
namespace {

using Json = nlohmann::json;

[[noreturn]] void Bad(const std::string& path, const std::string& rule) { throw std::invalid_argument(path + ": " + rule); }

Eigen::MatrixXd MatrixAt(const Json& m, const std::string& path) {
  if (!m.is_object() || !m.contains("rows") || !m.contains("cols") || !m.contains("data")) {
    Bad(path, "must be {\"rows\", \"cols\", \"data\"}");
  }
  const long rows = m["rows"].get<long>(), cols = m["cols"].get<long>();
  const Json& d = m["data"];
  if (rows < 0 || cols < 0 || !d.is_array() || static_cast<long>(d.size()) != rows * cols) {
    Bad(path + "/data", "must hold rows * cols numbers");
  }
  Eigen::MatrixXd out(rows, cols);
  for (long i = 0; i < rows * cols; ++i) {
    if (!d[i].is_number()) Bad(path + "/data/" + std::to_string(i), "must be a number");
    out(i / cols, i % cols) = d[i].get<double>();
  }
  return out;
}

sim::SinusoidalInput SinusoidsAt(const Json& f, Eigen::Index inputs, const std::string& path) {
  if (!f.is_array()) Bad(path, "must be an array of {\"omega\", \"amplitude\", \"phase\"}");
  sim::SinusoidalInput u;
  for (std::size_t k = 0; k < f.size(); ++k) {
    const std::string p = path + "/" + std::to_string(k);
    const Json& s = f[k];
    if (!s.is_object() || !s.contains("omega") || !s["omega"].is_number()) Bad(p + "/omega", "required number");
    if (!s.contains("amplitude") || !s["amplitude"].is_array() || static_cast<Eigen::Index>(s["amplitude"].size()) != inputs) {
      Bad(p + "/amplitude", "must have one entry per input (" + std::to_string(inputs) + ")");
    }
    const bool has_phase = s.contains("phase");
    if (has_phase && (!s["phase"].is_array() || s["phase"].size() != s["amplitude"].size())) {
      Bad(p + "/phase", "must have one entry per input");
    }
    sim::Sinusoid term;
    term.omega = s["omega"].get<double>();
    term.phasor.resize(inputs);
    // amplitude sin(w t + phase) = Re(amplitude e^{j (phase - pi/2)} e^{j w t}), as the engine writes it.
    for (Eigen::Index i = 0; i < inputs; ++i) {
      const double amp = s["amplitude"][i].get<double>();
      const double ph = has_phase ? s["phase"][i].get<double>() : 0.0;
      term.phasor(i) = std::polar(amp, ph - M_PI / 2.0);
    }
    u.push_back(std::move(term));
  }
  return u;
}

// A specify result: A~, the input matrix and the exact (eq. 52) forcing.
bool FromSpecifyResult(const Json& doc, Design* d) {
  if (!doc.contains("result") || doc.value("kind", "") != "specify") return false;
  if (doc.value("status", "") == "error") Bad("/status", "the job failed; there is no design to run");
  const Json& r = doc["result"];
  d->a = MatrixAt(r.at("a_tilde"), "/result/a_tilde");
  d->b = MatrixAt(r.at("forcing").at("input_matrix"), "/result/forcing/input_matrix");
  d->forcing = SinusoidsAt(r["forcing"]["exact"]["sinusoids"], d->b.cols(), "/result/forcing/exact/sinusoids");
  return true;
}

void FromModel(const Json& model, Design* d) {
  if (model.is_object() && model.contains("a_tilde") && model.contains("input_matrix")) {
    // The model block of a job result (models::ModelJson): the matrices are already there.
    d->a = MatrixAt(model["a_tilde"], "/model/a_tilde");
    d->b = MatrixAt(model["input_matrix"], "/model/input_matrix");
    d->model = model;
    return;
  }
  try {
    const Reader reader(model, "/model");
    models::ModelInstance m = models::ReadModel(reader);
    d->a = m.model->ClosedLoop(m.parameters);
    d->b = m.model->InputMatrix(m.parameters);
    d->model = models::ModelJson(*m.model, m.parameters);
    d->model["type"] = m.model->type();
    for (const char* k : {"links", "actuated", "actuation", "dampers", "gravity"}) {
      if (model.contains(k)) d->model[k] = model[k];
    }
  } catch (const JobError& e) {
    Bad(e.error().path, e.error().message);
  }
}

}  // namespace

Design ReadDesign(const Json& doc) {
  if (!doc.is_object()) Bad("", "a design must be a JSON object");
  Design d;
  const std::string plant = doc.value("plant", "linear");
  if (plant != "linear" && plant != "nonlinear") Bad("/plant", "must be 'linear' or 'nonlinear'");
  d.kind = plant == "linear" ? PlantKind::kLinear : PlantKind::kNonlinear;
  const Json* forcing = doc.contains("forcing") ? &doc["forcing"] : nullptr;
  if (FromSpecifyResult(doc, &d)) {
    forcing = nullptr;
  } else if (doc.contains("result") && doc["result"].contains("model")) {
    FromModel(doc["result"]["model"], &d);  // a simulate result of a plant model
    if (doc["result"].contains("forcing")) forcing = &doc["result"]["forcing"];
  } else if (doc.contains("model")) {
    FromModel(doc["model"], &d);
  } else if (doc.contains("system")) {
    const Json& s = doc["system"];
    d.a = MatrixAt(s.at("a"), "/system/a");
    d.b = s.contains("b") ? MatrixAt(s["b"], "/system/b") : Eigen::MatrixXd::Zero(d.a.rows(), 0);
  } else {
    Bad("", "give 'system', 'model', or a specify / simulate job result");
  }
  if (d.a.rows() == 0 || d.a.rows() != d.a.cols()) Bad("/system/a", "must be square and non-empty");
  if (d.b.rows() != d.a.rows()) Bad("/system/b", "must have as many rows as A");
  if (forcing != nullptr) d.forcing = SinusoidsAt(*forcing, d.b.cols(), "/forcing");
  d.initial_state = Eigen::VectorXd::Zero(d.a.rows());
  if (doc.contains("initial_state")) {
    const Json& z = doc["initial_state"];
    if (!z.is_array() || static_cast<Eigen::Index>(z.size()) != d.a.rows()) {
      Bad("/initial_state", "must have " + std::to_string(d.a.rows()) + " entries");
    }
    for (std::size_t i = 0; i < z.size(); ++i) d.initial_state(static_cast<Eigen::Index>(i)) = z[i].get<double>();
  }
  if (d.kind == PlantKind::kNonlinear && (!d.model.is_object() || d.model.value("type", "") != "pendulum_chain")) {
    Bad("/plant", "the nonlinear plant is the n-link pendulum: give a 'model' of type pendulum_chain");
  }
  return d;
}

namespace {

class LinearPlant final : public Plant {
 public:
  explicit LinearPlant(const Design& d) : d_(d) {
    phasors_ = sim::SteadyStatePhasors(d_.a, d_.b, d_.forcing);
    Reset();
  }
  const char* name() const override { return "linear"; }
  void Reset() override {
    t_ = 0;
    transient_ = d_.initial_state - sim::EvaluatePhasors(phasors_, d_.forcing, 0.0);
    z_ = d_.initial_state;
    step_ = -1;
  }
  void Step(double dt) override {
    if (dt != step_) {
      phi_ = (d_.a * dt).exp();
      step_ = dt;
    }
    transient_ = phi_ * transient_;
    t_ += dt;
    z_ = sim::EvaluatePhasors(phasors_, d_.forcing, t_) + transient_;
  }
  double time() const override { return t_; }
  const Eigen::VectorXd& state() const override { return z_; }
  Eigen::VectorXd input() const override { return sim::EvaluateInput(d_.forcing, d_.b.cols(), t_); }

 private:
  Design d_;
  Eigen::MatrixXcd phasors_;
  Eigen::MatrixXd phi_;
  Eigen::VectorXd transient_, z_;
  double t_ = 0, step_ = -1;
};

// Physical pieces of the pendulum, recovered from its parameters (by name) and its linear model.
struct Pendulum {
  int n = 0;
  Eigen::MatrixXd m0;       // m_ij: M(theta) = m_ij cos(theta_i - theta_j)
  Eigen::VectorXd g;        // gravity torque coefficients: g_i sin(theta_i)
  Eigen::MatrixXd springs;  // K_s
  Eigen::MatrixXd damping;  // -C
  Eigen::MatrixXd s;        // input torques
  Eigen::MatrixXd k;        // state feedback, u_applied = u(t) - K z
};

Pendulum ReadPendulum(const Design& d) {
  Pendulum p;
  const Json& m = d.model;
  p.n = m.value("links", static_cast<int>(d.a.rows() / 2));
  const int n = p.n;
  const Json& params = m.at("parameters");
  auto param = [&](const std::string& name, double fallback) {
    return params.contains(name) ? params[name].get<double>() : fallback;
  };
  Eigen::VectorXd mass(n), len(n);
  for (int i = 0; i < n; ++i) {
    mass(i) = param("M" + std::to_string(i + 1), 0.0);
    len(i) = param("l" + std::to_string(i + 1), 0.0);
  }
  const double gravity = m.value("gravity", 9.81);
  Eigen::VectorXd beyond = Eigen::VectorXd::Zero(n + 1);  // sum_{k >= i} M_k
  for (int i = n - 1; i >= 0; --i) beyond(i) = beyond(i + 1) + mass(i);
  // eq. 95 generalised.
  p.m0 = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    p.m0(i, i) = param("I" + std::to_string(i + 1), 0.0) + mass(i) * len(i) * len(i) / 4.0 + len(i) * len(i) * beyond(i + 1);
    for (int j = i + 1; j < n; ++j) p.m0(i, j) = p.m0(j, i) = len(i) * (mass(j) * len(j) / 2.0 + len(j) * beyond(j + 1));
  }
  p.g.resize(n);
  for (int i = 0; i < n; ++i) p.g(i) = gravity * len(i) * (mass(i) / 2.0 + beyond(i + 1));
  // Open loop from the closed loop: A = A~ + B K. The gains are the model's K parameters.
  const Eigen::Index inputs = d.b.cols(), states = d.a.rows();
  p.k = Eigen::MatrixXd::Zero(inputs, states);
  for (Eigen::Index r = 0; r < inputs; ++r)
    for (Eigen::Index c = 0; c < states; ++c) p.k(r, c) = param("K" + std::to_string(r * states + c + 1), 0.0);
  const Eigen::MatrixXd open = d.a + d.b * p.k;
  const Eigen::MatrixXd top = p.m0 * open.topRows(n);  // [-C, K_s - diag(g)]
  p.damping = top.leftCols(n);
  p.springs = top.rightCols(n);
  p.springs.diagonal() += p.g;
  p.s = p.m0 * d.b.topRows(n);
  return p;
}

Eigen::VectorXd Rhs(const Pendulum& p, const sim::SinusoidalInput& forcing, double t, const Eigen::VectorXd& z) {
  const int n = p.n;
  const Eigen::VectorXd w = z.head(n), th = z.tail(n);
  Eigen::MatrixXd mass(n, n);
  Eigen::VectorXd rhs = -p.g.cwiseProduct(th.array().sin().matrix()) + p.springs * th + p.damping * w;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      mass(i, j) = p.m0(i, j) * std::cos(th(i) - th(j));
      rhs(i) -= p.m0(i, j) * std::sin(th(i) - th(j)) * w(j) * w(j);
    }
  }
  const Eigen::VectorXd u = sim::EvaluateInput(forcing, p.s.cols(), t) - p.k * z;
  rhs += p.s * u;
  Eigen::VectorXd dz(2 * n);
  dz.head(n) = mass.llt().solve(rhs);
  dz.tail(n) = w;
  return dz;
}

class NonlinearPendulum final : public Plant {
 public:
  explicit NonlinearPendulum(const Design& d) : d_(d), p_(ReadPendulum(d)) {
    if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNDIALS context");
    const sunindextype n = static_cast<sunindextype>(d_.a.rows());
    y_ = N_VNew_Serial(n, ctx_);
    jac_ = SUNDenseMatrix(n, n, ctx_);
    ls_ = SUNLinSol_Dense(y_, jac_, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    if (!y_ || !jac_ || !ls_ || !mem_) throw std::runtime_error("CVODE allocation");
    Load(d_.initial_state, 0.0);
    if (CVodeInit(mem_, &NonlinearPendulum::F, 0.0, y_) != CV_SUCCESS ||
        CVodeSStolerances(mem_, 1e-9, 1e-11) != CV_SUCCESS || CVodeSetUserData(mem_, this) != CV_SUCCESS ||
        CVodeSetLinearSolver(mem_, ls_, jac_) != CV_SUCCESS || CVodeSetMaxNumSteps(mem_, 100000) != CV_SUCCESS) {
      throw std::runtime_error("CVODE setup");
    }
    z_ = d_.initial_state;
  }
  ~NonlinearPendulum() override {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(jac_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  const char* name() const override { return "nonlinear"; }
  void Reset() override {
    Load(d_.initial_state, 0.0);
    CVodeReInit(mem_, 0.0, y_);
    t_ = 0;
    z_ = d_.initial_state;
  }
  void Step(double dt) override {
    sunrealtype reached = t_;
    if (CVode(mem_, t_ + dt, y_, &reached, CV_NORMAL) < 0) {
      throw std::runtime_error("CVODE failed at t = " + std::to_string(t_) + " (the motion left the model's range?)");
    }
    t_ = reached;
    const sunrealtype* y = N_VGetArrayPointer(y_);
    for (Eigen::Index i = 0; i < z_.size(); ++i) z_(i) = y[i];
  }
  double time() const override { return t_; }
  const Eigen::VectorXd& state() const override { return z_; }
  Eigen::VectorXd input() const override { return sim::EvaluateInput(d_.forcing, d_.b.cols(), t_) - p_.k * z_; }

 private:
  static int F(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<NonlinearPendulum*>(user);
    const Eigen::Index n = self->z_.size();
    Eigen::Map<const Eigen::VectorXd> z(N_VGetArrayPointer(y), n);
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ydot), n) = Rhs(self->p_, self->d_.forcing, t, z);
    return 0;
  }
  void Load(const Eigen::VectorXd& z, double) {
    sunrealtype* y = N_VGetArrayPointer(y_);
    for (Eigen::Index i = 0; i < z.size(); ++i) y[i] = z(i);
  }

  Design d_;
  Pendulum p_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix jac_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  Eigen::VectorXd z_;
  double t_ = 0;
};

}  // namespace

std::unique_ptr<Plant> MakePlant(const Design& design) {
  if (design.kind == PlantKind::kNonlinear) return std::make_unique<NonlinearPendulum>(design);
  return std::make_unique<LinearPlant>(design);
}

Eigen::VectorXd PendulumRhs(const Design& design, double t, const Eigen::VectorXd& z) {
  return Rhs(ReadPendulum(design), design.forcing, t, z);
}

}  // namespace modeshaper::plant
