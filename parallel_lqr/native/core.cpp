// The native core: g, the plant's RK4 step and its drift, on Pinocchio's C++ library.
//
// Every operation repeats the Python path's (parallel_lqr.dynamics, .integration,
// .robot) in the same order, and the library is compiled with -ffp-contract=off
// (no fused multiply-add), so the results are the same doubles: Pinocchio's calls
// run the instantiations of libpinocchio_default, as its Python bindings do.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>

#include "core.hpp"

using plq::Vector;

namespace
{
  void set_error(char * error, size_t error_size, const char * message)
  {
    if (error != nullptr && error_size > 0)
      std::snprintf(error, error_size, "%s", message);
  }

  pinocchio::SE3 placement(const double * p)
  {
    Eigen::Matrix3d rotation;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        rotation(i, j) = p[3 * j + i];
    return pinocchio::SE3(rotation, Eigen::Vector3d(p[9], p[10], p[11]));
  }

  // x (+) dx: Pinocchio's integrate on q, plain addition on v (ParallelRobot.state_integrate)
  void state_integrate(plq_core & core, const double * x, const Vector & dx, Vector & out)
  {
    const int nq = core.nq, nv = core.nv;
    core.q = Eigen::Map<const Vector>(x, nq);
    core.dq = dx.head(nv);
    pinocchio::integrate(core.model, core.q, core.dq, core.q_next);
    for (int i = 0; i < nq; ++i)
      out[i] = core.q_next[i];
    for (int i = 0; i < nv; ++i)
      out[nq + i] = x[nq + i] + dx[nv + i];
  }

  // one step of parallel_lqr.integration.rk4_step, the same operations in the same order
  int rk4(plq_core & core, const double * x, double h, double * out)
  {
    const int nx = core.nx, ndx = 2 * core.nv;
    const bool vector_state = core.nq == core.nv;
    Vector &k1 = core.k1, &k2 = core.k2, &k3 = core.k3, &k4 = core.k4;
    Vector &stage = core.stage, &dx = core.dx;
    const double half = 0.5 * h;
    int code = plq::field(core, x, k1.data());
    if (code != PLQ_OK)
      return code;
    if (vector_state)
      for (int i = 0; i < nx; ++i)
        stage[i] = x[i] + half * k1[i];
    else
    {
      for (int i = 0; i < ndx; ++i)
        dx[i] = half * k1[i];
      state_integrate(core, x, dx, stage);
    }
    if ((code = plq::field(core, stage.data(), k2.data())) != PLQ_OK)
      return code;
    if (vector_state)
      for (int i = 0; i < nx; ++i)
        stage[i] = x[i] + half * k2[i];
    else
    {
      for (int i = 0; i < ndx; ++i)
        dx[i] = half * k2[i];
      state_integrate(core, x, dx, stage);
    }
    if ((code = plq::field(core, stage.data(), k3.data())) != PLQ_OK)
      return code;
    if (vector_state)
      for (int i = 0; i < nx; ++i)
        stage[i] = x[i] + h * k3[i];
    else
    {
      for (int i = 0; i < ndx; ++i)
        dx[i] = h * k3[i];
      state_integrate(core, x, dx, stage);
    }
    if ((code = plq::field(core, stage.data(), k4.data())) != PLQ_OK)
      return code;
    const double sixth = h / 6.0;
    if (vector_state)
      for (int i = 0; i < nx; ++i)
        out[i] = x[i] + sixth * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
    else
    {
      for (int i = 0; i < ndx; ++i)
        dx[i] = sixth * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
      state_integrate(core, x, dx, stage);
      for (int i = 0; i < nx; ++i)
        out[i] = stage[i];
    }
    return PLQ_OK;
  }

  void hold(plq_core & core, const double * u)
  {
    for (int i = 0; i < core.nu; ++i)
      core.tau[core.actuated[i]] = u[i];
  }
} // namespace

int plq::field(plq_core & core, const double * x, double * xdot)
{
  const int nq = core.nq, nv = core.nv;
  core.q = Eigen::Map<const Vector>(x, nq);
  core.v = Eigen::Map<const Vector>(x + nq, nv);
  const Vector &q = core.q, &v = core.v;
  const Vector * tau = &core.tau;
  const size_t n_wrenches = core.wrench_frames.size();
  if (n_wrenches > 0)
  {
    // tau + J^T w per wrench (ConstrainedDynamics._g_general), J^T w summed over the
    // six rows of J in order
    core.tau_stage = core.tau;
    for (size_t k = 0; k < n_wrenches; ++k)
    {
      core.frame_jacobian.setZero();
      pinocchio::computeFrameJacobian(
        core.model, core.data, q, core.wrench_frames[k], pinocchio::LOCAL_WORLD_ALIGNED,
        core.frame_jacobian);
      const double * w = &core.wrenches[6 * k];
      for (int j = 0; j < nv; ++j)
      {
        double sum = core.frame_jacobian(0, j) * w[0];
        for (int r = 1; r < 6; ++r)
          sum = sum + core.frame_jacobian(r, j) * w[r];
        core.tau_stage[j] = core.tau_stage[j] + sum;
      }
    }
    tau = &core.tau_stage;
  }
  const Vector & a = pinocchio::constraintDynamics(
    core.model, core.data, q, v, *tau, core.constraint_models, core.constraint_datas,
    core.proximal);
  // a NaN never meets the proximal tolerance: this also catches non-finite results
  if (core.proximal.iter >= core.proximal.max_iter)
    return PLQ_NOT_CONVERGED;
  for (int i = 0; i < nv; ++i)
    xdot[i] = x[nq + i];
  for (int i = 0; i < nv; ++i)
    xdot[nv + i] = a[i];
  return PLQ_OK;
}

double plq::drift(plq_core & core, const double * x)
{
  using pinocchio::LOCAL_WORLD_ALIGNED;
  core.q = Eigen::Map<const Vector>(x, core.nq);
  core.v = Eigen::Map<const Vector>(x + core.nq, core.nv);
  const Eigen::Ref<const Vector> q(core.q), v(core.v);
  pinocchio::forwardKinematics(core.model, core.kin, q, v);
  if (core.points_only)
  {
    double total = 0.0;
    for (const plq::Closure & c : core.closures)
    {
      const Eigen::Vector3d p =
        pinocchio::updateFramePlacement(core.model, core.kin, c.frame_a).translation()
        - pinocchio::updateFramePlacement(core.model, core.kin, c.frame_b).translation();
      const Eigen::Vector3d w =
        pinocchio::getFrameVelocity(core.model, core.kin, c.frame_a, LOCAL_WORLD_ALIGNED).linear()
        - pinocchio::getFrameVelocity(core.model, core.kin, c.frame_b, LOCAL_WORLD_ALIGNED)
            .linear();
      double pp = 0.0, ww = 0.0;
      for (int i : c.selected)
        pp = pp + p[i] * p[i];
      for (int i : c.selected)
        ww = ww + w[i] * w[i];
      total = total + (pp + ww);
    }
    return std::sqrt(total);
  }
  // F(x) = (Phi(q), J(q) v) on every row (ParallelRobot.state_constraint), then its norm
  const int nc = core.n_constraints;
  std::vector<double> & full = core.full;
  for (const plq::Closure & c : core.closures)
  {
    const pinocchio::SE3 ma = pinocchio::updateFramePlacement(core.model, core.kin, c.frame_a);
    const pinocchio::SE3 mb = pinocchio::updateFramePlacement(core.model, core.kin, c.frame_b);
    const pinocchio::Motion va =
      pinocchio::getFrameVelocity(core.model, core.kin, c.frame_a, LOCAL_WORLD_ALIGNED);
    const pinocchio::Motion vb =
      pinocchio::getFrameVelocity(core.model, core.kin, c.frame_b, LOCAL_WORLD_ALIGNED);
    const int r = c.first_row;
    const Eigen::Vector3d p = ma.translation() - mb.translation();
    const Eigen::Vector3d w = va.linear() - vb.linear();
    for (int i = 0; i < 3; ++i)
    {
      full[r + i] = p[i];
      full[nc + r + i] = w[i];
    }
    if (c.size == 6)
    {
      const Eigen::Matrix3d relative = ma.rotation().transpose() * mb.rotation();
      const Eigen::Vector3d angle = -(ma.rotation() * pinocchio::log3(relative));
      const Eigen::Vector3d rate = va.angular() - vb.angular();
      for (int i = 0; i < 3; ++i)
      {
        full[r + 3 + i] = angle[i];
        full[nc + r + 3 + i] = rate[i];
      }
    }
  }
  double total = 0.0;
  for (int row : core.rows)
    total = total + full[row] * full[row];
  for (int row : core.rows)
    total = total + full[nc + row] * full[nc + row];
  return std::sqrt(total);
}

extern "C" {

plq_core * plq_create(
  const char * model, size_t model_size, int n_closures, const int * sizes, const int * joints,
  const double * placements, const int * frames, int n_rows, const int * rows, int nu,
  const int * actuated, double absolute_accuracy, double relative_accuracy, double mu,
  int max_iter, char * error, size_t error_size)
{
  plq_core * core = nullptr;
  try
  {
    core = new plq_core();
    plq::load_model(core->model, std::string(model, model_size));
    const plq::Model & m = core->model;
    core->data = plq::Data(m);
    core->kin = plq::Data(m);
    core->nq = m.nq;
    core->nv = m.nv;
    core->nx = m.nq + m.nv;
    core->nu = nu;
    core->actuated.assign(actuated, actuated + nu);
    for (int a : core->actuated)
      if (a < 0 || a >= m.nv)
        throw std::invalid_argument("actuated velocity index out of range");
    core->rows.assign(rows, rows + n_rows);
    int first_row = 0;
    for (int k = 0; k < n_closures; ++k)
    {
      const int size = sizes[k];
      if (size != 3 && size != 6)
        throw std::invalid_argument("a closure has 3 or 6 rows");
      const auto type = size == 3 ? pinocchio::CONTACT_3D : pinocchio::CONTACT_6D;
      core->constraint_models.push_back(plq::ConstraintModel(
        type, m, joints[2 * k], placement(placements + 24 * k), joints[2 * k + 1],
        placement(placements + 24 * k + 12), pinocchio::LOCAL));
      plq::Closure c{size, frames[2 * k], frames[2 * k + 1], first_row, {}};
      if (c.frame_a < 0 || c.frame_a >= (int)m.nframes || c.frame_b < 0
          || c.frame_b >= (int)m.nframes)
        throw std::invalid_argument("closure frame out of range");
      for (int row : core->rows)
        if (row >= first_row && row < first_row + size)
          c.selected.push_back(row - first_row);
      core->points_only = core->points_only && size == 3;
      core->closures.push_back(c);
      first_row += size;
    }
    core->n_constraints = first_row;
    for (int row : core->rows)
      if (row < 0 || row >= first_row)
        throw std::invalid_argument("independent row out of range");
    for (const plq::ConstraintModel & cm : core->constraint_models)
      core->constraint_datas.push_back(plq::ConstraintData(cm));
    pinocchio::initConstraintDynamics(
      core->model, core->data, core->constraint_models, core->constraint_datas);
    core->proximal =
      pinocchio::ProximalSettings(absolute_accuracy, relative_accuracy, mu, max_iter);
    core->q = Vector::Zero(m.nq);
    core->v = Vector::Zero(m.nv);
    core->dq = Vector::Zero(m.nv);
    core->q_next = Vector::Zero(m.nq);
    core->tau = Vector::Zero(m.nv);
    core->tau_stage = Vector::Zero(m.nv);
    for (Vector * w : {&core->k1, &core->k2, &core->k3, &core->k4, &core->dx})
      *w = Vector::Zero(2 * m.nv);
    core->stage = Vector::Zero(core->nx);
    core->frame_jacobian = pinocchio::Data::Matrix6x::Zero(6, m.nv);
    core->full.assign(2 * first_row, 0.0);
    return core;
  }
  catch (const std::exception & exc)
  {
    set_error(error, error_size, exc.what());
  }
  catch (...)
  {
    set_error(error, error_size, "unknown C++ exception");
  }
  delete core;
  return nullptr;
}

void plq_destroy(plq_core * core)
{
  delete core;
}

int plq_nq(const plq_core * core)
{
  return core->nq;
}

int plq_nv(const plq_core * core)
{
  return core->nv;
}

int plq_g(plq_core * core, const double * x, const double * u, double * xdot)
{
  try
  {
    hold(*core, u);
    core->wrench_frames.clear();
    return plq::field(*core, x, xdot);
  }
  catch (...)
  {
    return PLQ_ERROR;
  }
}

int plq_step(
  plq_core * core, const double * x, const double * u, int n_wrenches, const int * wrench_frames,
  const double * wrenches, double h, int substeps, double * x_out, double * drift)
{
  try
  {
    hold(*core, u);
    core->wrench_frames.assign(wrench_frames, wrench_frames + n_wrenches);
    core->wrenches.assign(wrenches, wrenches + 6 * n_wrenches);
    for (int f : core->wrench_frames)
      if (f < 0 || f >= (int)core->model.nframes)
        return PLQ_ERROR;
    // PinocchioPlant.step: h / substeps per RK4 step, u held
    const double hs = h / substeps;
    const double * from = x;
    for (int s = 0; s < substeps; ++s)
    {
      const int code = rk4(*core, from, hs, x_out);
      if (code != PLQ_OK)
        return code;
      from = x_out;
    }
    *drift = plq::drift(*core, x_out);
    return PLQ_OK;
  }
  catch (...)
  {
    return PLQ_ERROR;
  }
}

int plq_drift(plq_core * core, const double * x, double * drift)
{
  try
  {
    *drift = plq::drift(*core, x);
    return PLQ_OK;
  }
  catch (...)
  {
    return PLQ_ERROR;
  }
}

} // extern "C"
