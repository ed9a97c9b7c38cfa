// Pinocchio behind the spatial rows' one signature (spatial_main.c), header-only: compiled from the pin
// wheel's headers with Eigen from Debian and the same -O3 -march=native -DNDEBUG as our code;
// libpinocchio_default is not linked (issue 13: its prebuilt URDF parser crashed when called from
// -march=native code). The model is built here by hand from the sp_pin_model table that
// benchmarks/spatial/spatial_bench.py writes from Pinocchio's Python model of the same URDF (joints on a
// principal axis as JointModelR{X,Y,Z} / P{X,Y,Z}, as Pinocchio's URDF parser makes them, others unaligned;
// one body per joint; the tool an OP_FRAME on the last joint). This file does not depend on the robot.
//
// Every entry reads q, dq, x (ddq or tau) through Eigen::Map (no copy in) and copies its result out of
// pinocchio::Data (7 to 49 doubles): pin_rnea data.tau; pin_crba the upper triangle of data.M only (crba
// computes only that; spatial_main.c compares the upper triangle); pin_aba data.ddq; pin_jacobian writes
// computeFrameJacobian(LOCAL_WORLD_ALIGNED) of the tool frame straight into the row-major 6 x n output;
// pin_coriolis data.C (computeCoriolisMatrix), row-major; pin_gravity data.g (computeGeneralizedGravity).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <cstdio>
#include <string>

extern "C" {
#include "spatial_pin.h"
}

namespace pin = pinocchio;

namespace {
pin::Model *model = nullptr;
pin::Data *data = nullptr;
pin::FrameIndex tool = 0;
int nv = 0;
typedef Eigen::Map<const Eigen::VectorXd> In;
typedef Eigen::Map<Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>> JacobianOut;

pin::JointModel joint_model(const sp_pin_joint &j)
{
    const Eigen::Vector3d a(j.axis[0], j.axis[1], j.axis[2]);
    if (j.kind == 'R') {
        if (a == Eigen::Vector3d::UnitX())
            return pin::JointModelRX();
        if (a == Eigen::Vector3d::UnitY())
            return pin::JointModelRY();
        if (a == Eigen::Vector3d::UnitZ())
            return pin::JointModelRZ();
        return pin::JointModelRevoluteUnaligned(a);
    }
    if (a == Eigen::Vector3d::UnitX())
        return pin::JointModelPX();
    if (a == Eigen::Vector3d::UnitY())
        return pin::JointModelPY();
    if (a == Eigen::Vector3d::UnitZ())
        return pin::JointModelPZ();
    return pin::JointModelPrismaticUnaligned(a);
}

Eigen::Matrix3d rotation(const double *r)
{
    Eigen::Matrix3d m;
    m << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    return m;
}
}  // namespace

// Builds the model and its data once; returns nv.
extern "C" int pin_setup(const sp_pin_model *m)
{
    model = new pin::Model;
    pin::JointIndex parent = 0;
    int frame = 0;
    for (int i = 0; i < m->joints; ++i) {
        const sp_pin_joint &j = m->joint[i];
        const pin::SE3 placement(rotation(j.rotation), Eigen::Vector3d(j.translation[0], j.translation[1], j.translation[2]));
        parent = model->addJoint(parent, joint_model(j), placement, j.name);
        frame = (int)model->addJointFrame(parent, frame);
        Eigen::Matrix3d I;
        I << j.inertia[0], j.inertia[1], j.inertia[2], j.inertia[1], j.inertia[3], j.inertia[4], j.inertia[2],
            j.inertia[4], j.inertia[5];
        model->appendBodyToJoint(parent, pin::Inertia(j.mass, Eigen::Vector3d(j.lever[0], j.lever[1], j.lever[2]), I),
                                 pin::SE3::Identity());
    }
    const pin::SE3 tip(rotation(m->tool_rotation),
                       Eigen::Vector3d(m->tool_translation[0], m->tool_translation[1], m->tool_translation[2]));
    tool = model->addFrame(pin::Frame(m->tool, parent, (pin::FrameIndex)frame, tip, pin::OP_FRAME));
    model->gravity.linear(Eigen::Vector3d(m->gravity[0], m->gravity[1], m->gravity[2]));
    data = new pin::Data(*model);
    nv = model->nv;
    return nv;
}

extern "C" void pin_rnea(const double *q, const double *dq, const double *ddq, const void *p, double *out)
{
    (void)p;
    pin::rnea(*model, *data, In(q, nv), In(dq, nv), In(ddq, nv));
    for (int i = 0; i < nv; ++i)
        out[i] = data->tau[i];
}

extern "C" void pin_crba(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)dq;
    (void)x;
    (void)p;
    pin::crba(*model, *data, In(q, nv));
    for (int i = 0; i < nv; ++i)
        for (int j = i; j < nv; ++j)
            out[nv * i + j] = data->M(i, j);
}

extern "C" void pin_aba(const double *q, const double *dq, const double *tau, const void *p, double *out)
{
    (void)p;
    pin::aba(*model, *data, In(q, nv), In(dq, nv), In(tau, nv));
    for (int i = 0; i < nv; ++i)
        out[i] = data->ddq[i];
}

extern "C" void pin_jacobian(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)dq;
    (void)x;
    (void)p;
    JacobianOut J(out, 6, nv);
    pin::computeFrameJacobian(*model, *data, In(q, nv), tool, pin::LOCAL_WORLD_ALIGNED, J);
}

extern "C" void pin_coriolis(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)x;
    (void)p;
    pin::computeCoriolisMatrix(*model, *data, In(q, nv), In(dq, nv));
    for (int i = 0; i < nv; ++i)
        for (int j = 0; j < nv; ++j)
            out[nv * i + j] = data->C(i, j);
}

extern "C" void pin_gravity(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)dq;
    (void)x;
    (void)p;
    pin::computeGeneralizedGravity(*model, *data, In(q, nv));
    for (int i = 0; i < nv; ++i)
        out[i] = data->g[i];
}
