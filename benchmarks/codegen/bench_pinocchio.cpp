// Time per call of the generated C (double) against Pinocchio's C++ on the
// same arm, in one run. The Pinocchio model is built from the generated
// arm3_params_default(), so both sides use the robot file's values; the
// results are compared before timing (max |difference| printed).
//
// Generated side, three ways: the four functions of the issue
// (mass_matrix, coriolis_matrix then C dq, gravity_torque, jacobian) and the
// same four as _sc entry points over one sincos per joint, and the
// joint mass_coriolis_gravity + jacobian. Pinocchio side: crba +
// nonLinearEffects + computeFrameJacobian (LOCAL_WORLD_ALIGNED).
// Usage: bench_pinocchio [states] [repeats] [label of the generated build]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "arm3.h"

namespace pin = pinocchio;
static const int N = ARM3_DOF;

static pin::Model planar_model(const arm3_params &p, pin::FrameIndex *tcp)
{
    pin::Model model;
    pin::JointIndex parent = 0;
    for (int i = 0; i < N; ++i) {
        const double offset = i == 0 ? 0.0 : p.length[i - 1];
        pin::SE3 placement(Eigen::Matrix3d::Identity(), Eigen::Vector3d(offset, 0, 0));
        parent = model.addJoint(parent, pin::JointModelRZ(), placement, "joint" + std::to_string(i + 1));
        Eigen::Matrix3d rot = Eigen::Matrix3d::Identity() * p.inertia[i];  // only zz acts in the plane
        model.appendBodyToJoint(parent, pin::Inertia(p.mass[i], Eigen::Vector3d(p.com[i], 0, 0), rot), pin::SE3::Identity());
    }
    pin::SE3 tip(Eigen::Matrix3d::Identity(), Eigen::Vector3d(p.length[N - 1], 0, 0));
    *tcp = model.addFrame(pin::Frame("tcp", parent, model.getFrameId("joint" + std::to_string(N)), tip, pin::OP_FRAME));
    model.gravity.linear(Eigen::Vector3d(0, -p.gravity, 0));
    return model;
}

template <class F>
static double median_ns_per_state(F f, int states, int repeats)
{
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        f();
        auto t1 = std::chrono::steady_clock::now();
        t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / states);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

int main(int argc, char **argv)
{
    const int states = argc > 1 ? std::atoi(argv[1]) : 2000;
    const int repeats = argc > 2 ? std::atoi(argv[2]) : 51;
    const char *variant = argc > 3 ? argv[3] : "parameters from the struct";
    arm3_params p;
    arm3_params_default(&p);
    pin::FrameIndex tcp;
    pin::Model model = planar_model(p, &tcp);
    pin::Data data(model);

    std::mt19937_64 rng(20240613);
    std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-2, 2);
    std::vector<Eigen::VectorXd> qs, dqs;
    for (int s = 0; s < states; ++s) {
        Eigen::VectorXd q(N), dq(N);
        for (int i = 0; i < N; ++i) { q[i] = angle(rng); dq[i] = rate(rng); }
        qs.push_back(q);
        dqs.push_back(dq);
    }

    // Same arm? Compare M, C dq + g and the pose Jacobian on every state.
    double diff = 0;
    Eigen::MatrixXd J6(6, N);
    for (int s = 0; s < states; ++s) {
        double M[N * N], C[N * N], g[N], J[3 * N], cdq[N];
        arm3_mass_matrix(qs[s].data(), &p, M);
        arm3_coriolis_matrix(qs[s].data(), dqs[s].data(), &p, C);
        arm3_gravity_torque(qs[s].data(), &p, g);
        arm3_jacobian(qs[s].data(), &p, J);
        pin::crba(model, data, qs[s]);
        data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
        pin::nonLinearEffects(model, data, qs[s], dqs[s]);
        J6.setZero();
        pin::computeFrameJacobian(model, data, qs[s], tcp, pin::LOCAL_WORLD_ALIGNED, J6);
        for (int i = 0; i < N; ++i) {
            cdq[i] = 0;
            for (int j = 0; j < N; ++j) {
                cdq[i] += C[i * N + j] * dqs[s][j];
                diff = std::max(diff, std::fabs(M[i * N + j] - data.M(i, j)));
            }
            diff = std::max(diff, std::fabs(cdq[i] + g[i] - data.nle[i]));
            diff = std::max(diff, std::fabs(J[i] - J6(0, i)));
            diff = std::max(diff, std::fabs(J[N + i] - J6(1, i)));
            diff = std::max(diff, std::fabs(J[2 * N + i] - J6(5, i)));
        }
    }
    std::printf("same arm: max |generated - pinocchio| over %d states = %.3g\n", states, diff);

    volatile double sink = 0;
    double M[N * N], C[N * N], g[N], J[3 * N], c[N];
    const double t_four = median_ns_per_state([&] {
        for (int s = 0; s < states; ++s) {
            const double *q = qs[s].data(), *dq = dqs[s].data();
            arm3_mass_matrix(q, &p, M);
            arm3_coriolis_matrix(q, dq, &p, C);
            for (int i = 0; i < N; ++i) {
                c[i] = 0;
                for (int j = 0; j < N; ++j) c[i] += C[i * N + j] * dq[j];
            }
            arm3_gravity_torque(q, &p, g);
            arm3_jacobian(q, &p, J);
            sink = sink + M[1] + c[0] + g[0] + J[0];
        }
    }, states, repeats);
    // The same four through the _sc entry points: one sin and cos per joint
    // (fused into sincos by the compiler), shared by all four calls.
    const double t_four_sc = median_ns_per_state([&] {
        double sq[N], cq[N];
        for (int s = 0; s < states; ++s) {
            const double *q = qs[s].data(), *dq = dqs[s].data();
            for (int i = 0; i < N; ++i) { sq[i] = std::sin(q[i]); cq[i] = std::cos(q[i]); }
            arm3_mass_matrix_sc(sq, cq, q, &p, M);
            arm3_coriolis_matrix_sc(sq, cq, q, dq, &p, C);
            for (int i = 0; i < N; ++i) {
                c[i] = 0;
                for (int j = 0; j < N; ++j) c[i] += C[i * N + j] * dq[j];
            }
            arm3_gravity_torque_sc(sq, cq, q, &p, g);
            arm3_jacobian_sc(sq, cq, q, &p, J);
            sink = sink + M[1] + c[0] + g[0] + J[0];
        }
    }, states, repeats);
    const double t_joint = median_ns_per_state([&] {
        for (int s = 0; s < states; ++s) {
            const double *q = qs[s].data(), *dq = dqs[s].data();
            arm3_mass_coriolis_gravity(q, dq, &p, M, c, g);
            arm3_jacobian(q, &p, J);
            sink = sink + M[1] + c[0] + g[0] + J[0];
        }
    }, states, repeats);
    const double t_pin = median_ns_per_state([&] {
        for (int s = 0; s < states; ++s) {
            pin::crba(model, data, qs[s]);
            pin::nonLinearEffects(model, data, qs[s], dqs[s]);
            pin::computeFrameJacobian(model, data, qs[s], tcp, pin::LOCAL_WORLD_ALIGNED, J6);
            sink = sink + data.M(0, 1) + data.nle[0] + J6(0, 0);
        }
    }, states, repeats);
    std::printf("generated C (%s), per state (median of %d runs over %d states):\n", variant, repeats, states);
    std::printf("  mass_matrix + coriolis_matrix*dq + gravity_torque + jacobian  %8.1f ns\n", t_four);
    std::printf("  the same four as _sc entry points, one sincos per joint       %8.1f ns\n", t_four_sc);
    std::printf("  mass_coriolis_gravity + jacobian                              %8.1f ns\n", t_joint);
    std::printf("  pinocchio crba + nonLinearEffects + computeFrameJacobian      %8.1f ns\n", t_pin);
    std::printf("  speed-up: %.1fx (four functions), %.1fx (four _sc), %.1fx (joint)\n", t_pin / t_four,
                t_pin / t_four_sc, t_pin / t_joint);
    return sink == 12345.0;
}
