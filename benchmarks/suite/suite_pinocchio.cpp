// Pinocchio behind the suite's one signature (suite_main.c), header-only: compiled from the pin wheel's
// headers (no PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, so every algorithm is instantiated here) and Eigen
// from Debian with the same -O3 -march=native as our code; libpinocchio_default is not linked at all.
// The model is built in code from arm3_params (as benchmarks/codegen/bench_pinocchio.cpp does): revolute
// z joints at the link lengths, each link's mass at its centre of mass, inertia I_i about z.
//
// pin_model_terms: crba (upper triangle, mirrored here) + nonLinearEffects (C dq + g, written into the
// C dq slot, g slot zero: suite_main.c compares C dq + g) + computeFrameJacobian of the TCP frame
// (LOCAL_WORLD_ALIGNED: rows x, y, rot z taken); the pose from the frame placement it updates, with
// phi = q1 + q2 + q3. pin_aba: aba (ddq).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "arm3.h"

namespace pin = pinocchio;
static const int N = ARM3_DOF;

namespace {
struct Arm {
    pin::Model model;
    pin::Data *data = nullptr;
    pin::FrameIndex tcp = 0;
    Eigen::Matrix<double, 6, Eigen::Dynamic> J6;
    Eigen::VectorXd q, dq, tau;
};
Arm *arm = nullptr;
}  // namespace

extern "C" void pin_setup(const arm3_params *p)
{
    arm = new Arm;
    pin::Model &model = arm->model;
    pin::JointIndex parent = 0;
    for (int i = 0; i < N; ++i) {
        const double offset = i == 0 ? 0.0 : p->length[i - 1];
        pin::SE3 placement(Eigen::Matrix3d::Identity(), Eigen::Vector3d(offset, 0, 0));
        parent = model.addJoint(parent, pin::JointModelRZ(), placement, "joint" + std::to_string(i + 1));
        Eigen::Matrix3d rot = Eigen::Matrix3d::Identity() * p->inertia[i];  // only zz acts in the plane
        model.appendBodyToJoint(parent, pin::Inertia(p->mass[i], Eigen::Vector3d(p->com[i], 0, 0), rot),
                                pin::SE3::Identity());
    }
    pin::SE3 tip(Eigen::Matrix3d::Identity(), Eigen::Vector3d(p->length[N - 1], 0, 0));
    arm->tcp = model.addFrame(
        pin::Frame("tcp", parent, model.getFrameId("joint" + std::to_string(N)), tip, pin::OP_FRAME));
    model.gravity.linear(Eigen::Vector3d(0, -p->gravity, 0));
    arm->data = new pin::Data(model);
    arm->J6.setZero(6, N);
    arm->q.setZero(N);
    arm->dq.setZero(N);
    arm->tau.setZero(N);
}

extern "C" void pin_model_terms(const double *q, const double *dq, const double *tau, const arm3_params *p,
                                double *out)
{
    (void)tau;
    (void)p;
    pin::Data &data = *arm->data;
    for (int i = 0; i < N; ++i) {
        arm->q[i] = q[i];
        arm->dq[i] = dq[i];
    }
    pin::crba(arm->model, data, arm->q);
    pin::nonLinearEffects(arm->model, data, arm->q, arm->dq);
    pin::computeFrameJacobian(arm->model, data, arm->q, arm->tcp, pin::LOCAL_WORLD_ALIGNED, arm->J6);
    const Eigen::Vector3d &x = data.oMf[arm->tcp].translation();
    out[0] = x[0];
    out[1] = x[1];
    out[2] = q[0] + q[1] + q[2];
    for (int i = 0; i < N; ++i) {
        out[3 + i] = arm->J6(0, i);
        out[3 + N + i] = arm->J6(1, i);
        out[3 + 2 * N + i] = arm->J6(5, i);
        for (int j = 0; j < N; ++j)
            out[3 + 3 * N + N * i + j] = i <= j ? data.M(i, j) : data.M(j, i);
        out[3 + 3 * N + N * N + i] = data.nle[i];
        out[3 + 3 * N + N * N + N + i] = 0.0;
    }
}

extern "C" void pin_aba(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)p;
    for (int i = 0; i < N; ++i) {
        arm->q[i] = q[i];
        arm->dq[i] = dq[i];
        arm->tau[i] = tau[i];
    }
    pin::aba(arm->model, *arm->data, arm->q, arm->dq, arm->tau);
    for (int i = 0; i < N; ++i)
        out[i] = arm->data->ddq[i];
}
