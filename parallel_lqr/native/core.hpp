// The handle of the native core: everything one robot's dynamics needs in C++.
//
// Built once per ConstrainedDynamics from the Pinocchio model (serialized by
// Python's Model.saveToString) and the loop closures as plain arrays.  Every
// translation unit of this folder includes this header; a new algorithm adds
// its members (Data, work arrays) at the end of plq_core and sets them up in
// its own init function called from plq_create (core.cpp).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include "api.h"

namespace plq
{
  using Model = pinocchio::Model;
  using Data = pinocchio::Data;
  using ConstraintModel = pinocchio::RigidConstraintModel;
  using ConstraintData = pinocchio::RigidConstraintData;
  using ConstraintModels = PINOCCHIO_STD_VECTOR_WITH_EIGEN_ALLOCATOR(ConstraintModel);
  using ConstraintDatas = PINOCCHIO_STD_VECTOR_WITH_EIGEN_ALLOCATOR(ConstraintData);
  using Vector = Eigen::VectorXd;

  /// One loop closure as the Python side sees it (ParallelRobot.closures).
  struct Closure
  {
    int size;                  // 3 (point) or 6 (frame)
    int frame_a, frame_b;      // operational frames of the two closure points
    int first_row;             // first row of this closure in the full residual
    std::vector<int> selected; // its rows kept among the independent rows (local 0..size-1)
  };
} // namespace plq

namespace plq
{
  struct DerivativesWork; // derivatives.cpp
}

struct plq_core
{
  plq::Model model;
  plq::Data data; // constraintDynamics (g) and the Jacobians of external wrenches
  plq::Data kin;  // the drift check
  plq::ConstraintModels constraint_models;
  plq::ConstraintDatas constraint_datas;
  pinocchio::ProximalSettings proximal;
  int nq = 0, nv = 0, nu = 0, nx = 0;
  int n_constraints = 0;   // rows of the full residual
  bool points_only = true; // drift without forming F (ParallelRobot.drift)
  std::vector<int> actuated; // velocity index of each actuator
  std::vector<int> rows;     // the independent rows of the full residual (ParallelRobot.rows)
  std::vector<plq::Closure> closures;

  // work arrays of g and the plant step; Pinocchio is called with VectorXd (and
  // Eigen::Ref) arguments only, the types of libpinocchio_default's explicit
  // instantiations: the machine code its Python bindings run, and a quicker compile
  plq::Vector q, v;      // the configuration and velocity of x
  plq::Vector dq, q_next; // the configuration part of a retraction
  plq::Vector tau;       // S u (the rest stays 0)
  plq::Vector tau_stage; // S u + J^T w with external wrenches
  plq::Vector k1, k2, k3, k4, stage, dx;
  pinocchio::Data::Matrix6x frame_jacobian;
  std::vector<int> wrench_frames;
  std::vector<double> wrenches; // 6 per wrench: force, moment (world axes)
  std::vector<double> full;     // F(x) of the drift check with frame closures

  // the exact derivatives' Data and work arrays, made at their first call (derivatives.cpp)
  std::shared_ptr<plq::DerivativesWork> derivatives;
};

namespace plq
{
  /// The model Python's Model.saveToString wrote (model_io.cpp: its own translation
  /// unit, as Pinocchio's serialization headers take as long to compile as the rest).
  void load_model(Model & model, const std::string & text);
  /// xdot = (v, a) at x with the held tau (and the wrenches of core->wrench_frames);
  /// PLQ_NOT_CONVERGED when the proximal iterations stop at max_iter.
  int field(plq_core & core, const double * x, double * xdot);
  /// ||F(x)||, as ParallelRobot.drift.
  double drift(plq_core & core, const double * x);
} // namespace plq
