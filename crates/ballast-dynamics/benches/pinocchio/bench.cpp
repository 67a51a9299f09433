// Side-by-side timing of Pinocchio's C++ (the libpinocchio shipped in the `pin` wheel) for
// docs/performance/dynamics.md. Same robots and the same fixed inputs as
// crates/ballast-dynamics/benches/dynamics.rs. Build and run: see build.sh next to this file.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace pinocchio;

// minimum over `reps` batches of ~2 ms (n calibrated on 1000 calls): on a loaded machine the
// least disturbed batch (as benches/side_by_side.rs)
template <class F>
double time_us(F f, long n, int reps) {
  if (n <= 0) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 1000; ++i) f();
    double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / 1000;
    n = std::max(200L, (long)(2000.0 / us));
  }
  std::vector<double> r;
  for (int k = 0; k < reps; ++k) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n; ++i) f();
    auto t1 = std::chrono::steady_clock::now();
    r.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n);
  }
  return *std::min_element(r.begin(), r.end());
}

static void bench(const char* name, const Model& m) {
  Data d(m);
  const int nv = m.nv;
  Eigen::VectorXd v(nv), a(nv);
  for (int i = 0; i < nv; ++i) {
    v[i] = 0.5 + 0.11 * i;
    a[i] = -0.2 + 0.07 * i;
  }
  // q: same angles as the Rust bench (continuous joints as (cos, sin)); a free-flyer at
  // (0.1, -0.2, 0.3) with the quaternion (0.1, 0.2, 0.3, 0.9) normalised
  Eigen::VectorXd q(m.nq);
  const bool ff = m.joints[1].shortname() == "JointModelFreeFlyer";
  const int off = ff ? 6 : 0;
  if (ff) {
    double qn = std::sqrt(0.01 + 0.04 + 0.09 + 0.81);
    q.head<7>() << 0.1, -0.2, 0.3, 0.1 / qn, 0.2 / qn, 0.3 / qn, 0.9 / qn;
  }
  for (JointIndex j = ff ? 2 : 1; j < (JointIndex)m.njoints; ++j) {
    int iv = m.idx_vs[j], iq = m.idx_qs[j];
    double ang = 0.3 - 0.17 * (iv - off);
    if (m.nqs[j] == 2) {
      q[iq] = std::cos(ang);
      q[iq + 1] = std::sin(ang);
    } else {
      q[iq] = ang;
    }
  }
  const long n = std::getenv("BENCH_N") ? std::atol(std::getenv("BENCH_N")) : 0;
  const int reps = 31;
  volatile double sink = 0;
  double t_rnea = time_us([&] { rnea(m, d, q, v, a); sink = d.tau[0]; }, n, reps);
  double t_crba = time_us([&] { crba(m, d, q); sink = d.M(0, 0); }, n, reps);
  double t_crba_sym = time_us([&] {
    crba(m, d, q);
    d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
    sink = d.M(1, 0);
  }, n, reps);
  double t_g = time_us([&] { computeGeneralizedGravity(m, d, q); sink = d.g[0]; }, n, reps);
  double t_c = time_us([&] { computeCoriolisMatrix(m, d, q, v); sink = d.C(0, 0); }, n, reps);
  double t_aba = time_us([&] { aba(m, d, q, v, a); sink = d.ddq[0]; }, n, reps);
  double t_nle = time_us([&] { nonLinearEffects(m, d, q, v); sink = d.nle[0]; }, n, reps);
  double t_minv = time_us([&] {
    computeMinverse(m, d, q);
    d.Minv.triangularView<Eigen::StrictlyLower>() = d.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    sink = d.Minv(0, 0);
  }, n, reps);
  (void)sink;
  std::printf("%s nv=%d rnea %.3f crba %.3f crba+sym %.3f gravity %.3f coriolis %.3f aba %.3f nle %.3f minv+sym %.3f (us/call, min of %d batches)\n",
              name, nv, t_rnea, t_crba, t_crba_sym, t_g, t_c, t_aba, t_nle, t_minv, reps);
}

int main(int argc, char** argv) {
  std::string root = argc > 1 ? argv[1] : ".";
  Model full;
  pinocchio::urdf::buildModel(root + "/tests/data/dynamics/panda.urdf", full);
  std::vector<JointIndex> lock = {full.getJointId("panda_finger_joint1"),
                                  full.getJointId("panda_finger_joint2")};
  Model panda = buildReducedModel(full, lock, neutral(full));
  bench("panda7", panda);
  Model arm;
  pinocchio::urdf::buildModel(root + "/models/paper_arm.urdf", arm);
  bench("paper_arm", arm);
  // floating base (free-flyer): the Panda (fingers locked) and a humanoid-sized tree
  Model ffull;
  pinocchio::urdf::buildModel(root + "/tests/data/dynamics/panda.urdf", JointModelFreeFlyer(), ffull);
  std::vector<JointIndex> flock = {ffull.getJointId("panda_finger_joint1"),
                                   ffull.getJointId("panda_finger_joint2")};
  Model fpanda = buildReducedModel(ffull, flock, neutral(ffull));
  bench("panda7_floating", fpanda);
  Model talos;
  pinocchio::urdf::buildModel(root + "/tests/data/dynamics-floating/talos_reduced.urdf", JointModelFreeFlyer(), talos);
  bench("talos_floating", talos);
  Model solo;
  pinocchio::urdf::buildModel(root + "/tests/data/dynamics-floating/solo12.urdf", JointModelFreeFlyer(), solo);
  bench("solo12_floating", solo);
  return 0;
}
