// Exact derivatives of the constrained dynamics x_dot = g(x, u), fused, in C++.
//
// The computation of ConstrainedDynamics._derivatives_fused (parallel_lqr/dynamics.py),
// in the same order; its docstring holds the mathematics.  One constraintDynamics
// gives a and the multipliers (each closure's force in the axes of its frame a);
// one computeRNEADerivatives takes those forces as external forces, plus the term
// that makes the force on body b turn with body a; one
// computeForwardKinematicsDerivatives gives the closure points' acceleration
// derivatives; one LU solve of the KKT derivative system
//
//   [M, -J^T; J, 0] [da/dp; dlam/dp] = -[d r1/dp; d r2/dp]   (p = q, v, u)
//
// gives g_x and g_u.  The Python method stays the reference and the fallback: this
// code returns a code instead of deciding anything (proximal iterations not
// converged, a singular KKT matrix), and Python then takes its own path.  The
// results are not bit-identical to Python's (Eigen's products and LU against
// numpy's and LAPACK's); the tests hold them equal to 1e-12 relative.

#include <memory>
#include <vector>

#include <Eigen/LU>

#include <pinocchio/algorithm/frames-derivatives.hpp>
#include <pinocchio/algorithm/kinematics-derivatives.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

#include "core.hpp"
#include "derivatives.h"

namespace plq
{
  using pinocchio::LOCAL;
  using pinocchio::LOCAL_WORLD_ALIGNED;
  using Matrix3x = Eigen::Matrix<double, 3, Eigen::Dynamic>;
  using Matrix6x = pinocchio::Data::Matrix6x;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// One closure as the derivative sees it (ConstrainedDynamics._fused_setup's plan).
  struct DerivativeClosure
  {
    int size;                     // 3 (point) or 6 (frame)
    int first_row;                // first row of its force in Pinocchio's lambda_c
    pinocchio::JointIndex joint_a, joint_b;
    pinocchio::SE3 placement_a, placement_b; // the closure frames in their joints
    Matrix6 dual_a, dual_b;       // move a closure-frame force to the joints
    std::vector<int> src, dst;    // its independent rows, and their rows in the KKT system
  };

  /// Work arrays of the derivative, made at its first call (plq_core::derivatives).
  struct DerivativesWork
  {
    Data dd; // RNEA and kinematics derivatives (core.data keeps constraintDynamics')
    std::vector<DerivativeClosure> closures;
    std::vector<pinocchio::Force> fext;
    Vector q, v, tau, a; // the types of libpinocchio_default's instantiations (below)
    Eigen::MatrixXd kkt, rhs, top, sol;
    Matrix6x jac_a, jac_b, jac_w, jac_l, v_dq6, a_dq6, a_dv6, a_da6, da_dq, da_dv, db_dq, db_dv;
    Matrix3x v_dq3, a_da3, dq_a, dv_a, dq_b, dv_b, relative, lin_dq, lin_dv;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu;

    explicit DerivativesWork(const plq_core & core)
    : dd(core.model)
    {
      const int n = core.nv, r = static_cast<int>(core.rows.size()), nu = core.nu;
      std::vector<int> selected(core.n_constraints, -1);
      for (int k = 0; k < r; ++k)
        selected[core.rows[k]] = k;
      for (std::size_t k = 0; k < core.closures.size(); ++k)
      {
        const pinocchio::RigidConstraintModel & cm = core.constraint_models[k];
        DerivativeClosure c;
        c.size = core.closures[k].size;
        c.first_row = core.closures[k].first_row;
        c.joint_a = cm.joint1_id;
        c.joint_b = cm.joint2_id;
        c.placement_a = cm.joint1_placement;
        c.placement_b = cm.joint2_placement;
        c.dual_a = c.placement_a.toDualActionMatrix();
        c.dual_b = c.placement_b.toDualActionMatrix();
        for (int i = 0; i < c.size; ++i)
          if (selected[c.first_row + i] >= 0)
          {
            c.src.push_back(i);
            c.dst.push_back(n + selected[c.first_row + i]);
          }
        closures.push_back(c);
      }
      fext.assign(core.model.njoints, pinocchio::Force::Zero());
      q = Vector::Zero(core.nq);
      v = Vector::Zero(n);
      tau = Vector::Zero(n);
      a = Vector::Zero(n);
      kkt = Eigen::MatrixXd::Zero(n + r, n + r); // the lower right block stays 0
      rhs = Eigen::MatrixXd::Zero(n + r, 2 * n + nu);
      for (int k = 0; k < nu; ++k)
        rhs(core.actuated[k], 2 * n + k) = 1.0; // the u columns: [S; 0], constant
      top = Eigen::MatrixXd::Zero(n, n);
      sol = Eigen::MatrixXd::Zero(n + r, 2 * n + nu);
      for (Matrix6x * m :
           {&jac_a, &jac_b, &jac_w, &jac_l, &v_dq6, &a_dq6, &a_dv6, &a_da6, &da_dq, &da_dv, &db_dq,
            &db_dv})
        *m = Matrix6x::Zero(6, n);
      for (Matrix3x * m : {&v_dq3, &a_da3, &dq_a, &dv_a, &dq_b, &dv_b, &relative, &lin_dq, &lin_dv})
        *m = Matrix3x::Zero(3, n);
      lu = Eigen::PartialPivLU<Eigen::MatrixXd>(n + r);
    }
  };

  namespace
  {
    /// d/dq, d/dv (a held) of the world classical acceleration of a point
    /// (Pinocchio's; computeForwardKinematicsDerivatives first).
    void point_derivatives(
      const plq_core & core,
      DerivativesWork & w,
      pinocchio::JointIndex joint,
      const pinocchio::SE3 & placement,
      Matrix3x & dq,
      Matrix3x & dv)
    {
      // only the columns of the joint's support are written: the outputs used start at 0
      dq.setZero();
      dv.setZero();
      // Eigen::Ref arguments: the instantiation compiled into libpinocchio_default
      Eigen::Ref<Matrix3x> v_dq(w.v_dq3), a_dq(dq), a_dv(dv), a_da(w.a_da3);
      pinocchio::getPointClassicAccelerationDerivatives(
        core.model, w.dd, joint, placement, LOCAL_WORLD_ALIGNED, v_dq, a_dq, a_dv, a_da);
    }

    /// The same for a frame: its origin's classical acceleration and its world angular
    /// acceleration (ConstrainedDynamics._acceleration_derivatives), with the frame's
    /// Jacobian and rotation at q from constraintDynamics' kinematics (core.data).
    void frame_derivatives(
      plq_core & core,
      DerivativesWork & w,
      pinocchio::JointIndex joint,
      const pinocchio::SE3 & placement,
      Matrix6x & dq,
      Matrix6x & dv)
    {
      point_derivatives(core, w, joint, placement, w.lin_dq, w.lin_dv);
      w.a_dq6.setZero();
      w.a_dv6.setZero();
      pinocchio::getFrameAccelerationDerivatives(
        core.model, w.dd, joint, placement, LOCAL, w.v_dq6, w.a_dq6, w.a_dv6, w.a_da6);
      const pinocchio::Motion alpha = placement.actInv(w.dd.a[joint]); // LOCAL acceleration
      w.jac_l.setZero();
      pinocchio::getFrameJacobian(core.model, core.data, joint, placement, LOCAL, w.jac_l);
      const Eigen::Matrix3d rot = (core.data.oMi[joint] * placement).rotation();
      dq.topRows<3>() = w.lin_dq;
      dv.topRows<3>() = w.lin_dv;
      // world angular acceleration = R alpha_local; d(R w)/dq = R (dw/dq - [w]x J_w)
      dq.bottomRows<3>() =
        rot * (w.a_dq6.bottomRows<3>() - pinocchio::skew(alpha.angular()) * w.jac_l.bottomRows<3>());
      dv.bottomRows<3>() = rot * w.a_dv6.bottomRows<3>();
    }

    int derivatives(
      plq_core & core,
      const double * x,
      const double * u,
      int n_wrenches,
      const int * wrench_frames,
      const double * wrenches,
      double * xdot,
      double * jacobians)
    {
      if (!core.derivatives)
        core.derivatives = std::make_shared<DerivativesWork>(core);
      DerivativesWork & w = *core.derivatives;
      const Model & model = core.model;
      Data & dp = core.data;
      const int n = core.nv, nu = core.nu;
      for (int k = 0; k < n_wrenches; ++k)
        if (wrench_frames[k] < 0 || wrench_frames[k] >= static_cast<int>(model.nframes))
          return PLQ_ERROR;
      // copied into vectors: Pinocchio's calls then run the instantiations compiled into
      // libpinocchio_default (as its Python bindings do), not copies compiled here
      w.q = Eigen::Map<const Vector>(x, core.nq);
      w.v = Eigen::Map<const Vector>(x + core.nq, n);
      const Vector & q = w.q;
      const Vector & v = w.v;
      const Eigen::Ref<const Vector> q_ref(w.q), v_ref(w.v);

      w.tau.setZero();
      for (int k = 0; k < nu; ++k)
        w.tau[core.actuated[k]] = u[k];
      for (int k = 0; k < n_wrenches; ++k)
      {
        w.jac_w.setZero();
        pinocchio::computeFrameJacobian(
          model, dp, q, wrench_frames[k], LOCAL_WORLD_ALIGNED, w.jac_w);
        w.tau.noalias() += w.jac_w.transpose() * Eigen::Map<const Vector6>(wrenches + 6 * k);
      }
      w.a = pinocchio::constraintDynamics(
        model, dp, q, v, w.tau, core.constraint_models, core.constraint_datas, core.proximal);
      // a NaN never meets the proximal tolerance: this also catches non-finite results
      if (core.proximal.iter >= core.proximal.max_iter)
        return PLQ_NOT_CONVERGED;
      const Vector & lam_all = dp.lambda_c; // each closure's force in its frame-a axes

      // the closures' forces as external forces of the RNEA derivatives; top collects
      // J_b^T [f_b]x (J_w,a - J_w,b) (and the moment's term) over the closures
      for (pinocchio::Force & f : w.fext)
        f.setZero();
      w.top.setZero();
      for (const DerivativeClosure & c : w.closures)
      {
        w.jac_a.setZero();
        w.jac_b.setZero();
        pinocchio::getFrameJacobian(
          model, dp, c.joint_a, c.placement_a, LOCAL_WORLD_ALIGNED, w.jac_a);
        pinocchio::getFrameJacobian(
          model, dp, c.joint_b, c.placement_b, LOCAL_WORLD_ALIGNED, w.jac_b);
        for (std::size_t i = 0; i < c.src.size(); ++i)
        {
          w.kkt.row(c.dst[i]).head(n) = w.jac_a.row(c.src[i]) - w.jac_b.row(c.src[i]);
          w.kkt.col(c.dst[i]).head(n) = w.kkt.row(c.dst[i]).head(n).transpose();
        }
        const Eigen::Matrix3d rot_a = (dp.oMi[c.joint_a] * c.placement_a).rotation();
        const Eigen::Matrix3d rot_b_t =
          (dp.oMi[c.joint_b] * c.placement_b).rotation().transpose();
        w.relative = w.jac_a.bottomRows<3>() - w.jac_b.bottomRows<3>();
        if (c.size == 3)
        {
          const Eigen::Vector3d lam = lam_all.segment<3>(c.first_row);
          w.fext[c.joint_a].toVector().noalias() += c.dual_a.leftCols<3>() * lam;
          const Eigen::Vector3d f_b = rot_a * lam; // minus the world force on b
          const Eigen::Vector3d local_b = rot_b_t * f_b;
          w.top.noalias() += w.jac_b.topRows<3>().transpose() * (pinocchio::skew(f_b) * w.relative);
          w.fext[c.joint_b].toVector().noalias() -= c.dual_b.leftCols<3>() * local_b;
        }
        else
        {
          const Vector6 lam = lam_all.segment<6>(c.first_row);
          w.fext[c.joint_a].toVector().noalias() += c.dual_a * lam;
          const Eigen::Vector3d f_b = rot_a * lam.head<3>(), m_b = rot_a * lam.tail<3>();
          Vector6 local_b;
          local_b.head<3>() = rot_b_t * f_b;
          local_b.tail<3>() = rot_b_t * m_b;
          w.top.noalias() +=
            w.jac_b.topRows<3>().transpose() * (pinocchio::skew(f_b) * w.relative)
            + w.jac_b.bottomRows<3>().transpose() * (pinocchio::skew(m_b) * w.relative);
          w.fext[c.joint_b].toVector().noalias() -= c.dual_b * local_b;
        }
      }
      for (int k = 0; k < n_wrenches; ++k) // world-fixed wrenches: d(R^T w)/dq = [R^T w]x J_w
      {
        const pinocchio::Frame & frame = model.frames[wrench_frames[k]];
        const Eigen::Map<const Vector6> wr(wrenches + 6 * k);
        w.jac_w.setZero();
        pinocchio::getFrameJacobian(
          model, dp, frame.parentJoint, frame.placement, LOCAL_WORLD_ALIGNED, w.jac_w);
        const Eigen::Matrix3d rot_t =
          (dp.oMi[frame.parentJoint] * frame.placement).rotation().transpose();
        const Eigen::Vector3d force = wr.head<3>(), moment = wr.tail<3>();
        w.top.noalias() +=
          w.jac_w.topRows<3>().transpose() * (pinocchio::skew(force) * w.jac_w.bottomRows<3>())
          + w.jac_w.bottomRows<3>().transpose() * (pinocchio::skew(moment) * w.jac_w.bottomRows<3>());
        Vector6 local;
        local.head<3>() = rot_t * force;
        local.tail<3>() = rot_t * moment;
        w.fext[frame.parentJoint].toVector().noalias() += frame.placement.toDualActionMatrix() * local;
      }

      Data & dd = w.dd;
      const Eigen::Ref<const Vector> a_ref(w.a);
      pinocchio::computeRNEADerivatives(model, dd, q_ref, v_ref, a_ref, w.fext);
      // Pinocchio fills the upper triangle of M only (its Python binding completes it)
      dd.M.triangularView<Eigen::StrictlyLower>() =
        dd.M.transpose().triangularView<Eigen::StrictlyLower>();
      w.rhs.topLeftCorner(n, n) = w.top - dd.dtau_dq; // -dr1/dq
      w.rhs.block(0, n, n, n) = -dd.dtau_dv;          // -dr1/dv
      w.kkt.topLeftCorner(n, n) = dd.M;

      pinocchio::computeForwardKinematicsDerivatives(model, dd, q_ref, v_ref, a_ref);
      for (const DerivativeClosure & c : w.closures) // -dr2/dq, -dr2/dv
      {
        if (c.src.empty())
          continue;
        if (c.size == 3)
        {
          point_derivatives(core, w, c.joint_a, c.placement_a, w.dq_a, w.dv_a);
          point_derivatives(core, w, c.joint_b, c.placement_b, w.dq_b, w.dv_b);
          for (std::size_t i = 0; i < c.src.size(); ++i)
          {
            w.rhs.row(c.dst[i]).head(n) = w.dq_b.row(c.src[i]) - w.dq_a.row(c.src[i]);
            w.rhs.row(c.dst[i]).segment(n, n) = w.dv_b.row(c.src[i]) - w.dv_a.row(c.src[i]);
          }
        }
        else
        {
          frame_derivatives(core, w, c.joint_a, c.placement_a, w.da_dq, w.da_dv);
          frame_derivatives(core, w, c.joint_b, c.placement_b, w.db_dq, w.db_dv);
          for (std::size_t i = 0; i < c.src.size(); ++i)
          {
            w.rhs.row(c.dst[i]).head(n) = w.db_dq.row(c.src[i]) - w.da_dq.row(c.src[i]);
            w.rhs.row(c.dst[i]).segment(n, n) = w.db_dv.row(c.src[i]) - w.da_dv.row(c.src[i]);
          }
        }
      }

      // partial pivoting as LAPACK's gesv; an exact zero pivot is what makes gesv's info > 0
      w.lu.compute(w.kkt);
      if ((w.lu.matrixLU().diagonal().array() == 0.0).any())
        return PLQ_SINGULAR;
      w.sol.noalias() = w.lu.solve(w.rhs);

      Eigen::Map<Vector> xd(xdot, 2 * n);
      xd.head(n) = v;
      xd.tail(n) = w.a;
      // [g_x, g_u]: [0, I, 0] above, the solve's first n rows below
      Eigen::Map<RowMajor> out(jacobians, 2 * n, 2 * n + nu);
      out.topRows(n).setZero();
      out.block(0, n, n, n).setIdentity();
      out.bottomRows(n) = w.sol.topRows(n);
      return PLQ_OK;
    }
  } // namespace
} // namespace plq

extern "C" int plq_derivatives(
  plq_core * core,
  const double * x,
  const double * u,
  int n_wrenches,
  const int * wrench_frames,
  const double * wrenches,
  double * xdot,
  double * jacobians)
{
  try
  {
    return plq::derivatives(*core, x, u, n_wrenches, wrench_frames, wrenches, xdot, jacobians);
  }
  catch (...)
  {
    return PLQ_ERROR;
  }
}

extern "C" int plq_derivatives_along(
  plq_core * core,
  int n,
  const double * xs,
  const double * us,
  double * xdots,
  double * jacobians,
  int * code)
{
  const std::ptrdiff_t nx = core->nx, nu = core->nu, ndx = 2 * core->nv;
  const std::ptrdiff_t block = ndx * (ndx + nu);
  *code = PLQ_OK;
  for (int k = 0; k < n; ++k)
  {
    int status;
    try
    {
      status = plq::derivatives(
        *core, xs + k * nx, us + k * nu, 0, nullptr, nullptr, xdots + k * ndx,
        jacobians + k * block);
    }
    catch (...)
    {
      status = PLQ_ERROR;
    }
    if (status != PLQ_OK)
    {
      *code = status;
      return k;
    }
  }
  return n;
}
