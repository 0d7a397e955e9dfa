/* C entry points of the Eigen peer for the M7 bench image (no heap, no exceptions). */
#include "../peer_eigen/eigen_block.hpp"

extern "C" {
#include "m7cycle.h"
}

namespace {
peer::Kf51 kf51;
peer::Kf39 kf39;

template <class KF>
void load(KF &kf, const ud_problem_t *p, const double *h, const double *r)
{
    kf.load(*p);
    const int n = KF::NX + KF::NY;
    for (int s = 0; s < peer::NMEAS; ++s) {
        for (int i = 0; i < n; ++i) {
            kf.H(i, s) = h[s * n + i];
        }
        kf.R[s] = r[s];
        kf.innov[s] = 0.0;
    }
}
} // namespace

extern "C" void eigen_block_m7_load(int shape, const ud_problem_t *p, const double *h, const double *r)
{
    if (shape == 0) {
        load(kf51, p, h, r);
    } else {
        load(kf39, p, h, r);
    }
}

extern "C" void eigen_block_m7_cycle(int shape)
{
    if (shape == 0) {
        kf51.cycle();
    } else {
        kf39.cycle();
    }
}

extern "C" double eigen_block_m7_p(int shape, int i, int j)
{
    return shape == 0 ? kf51.P(i, j) : kf39.P(i, j);
}
