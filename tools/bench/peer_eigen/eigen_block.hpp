/*
 * Block-sparse conventional Kalman filter in Eigen 3, the peer of the UD filter
 * cycle (issue 11): fixed-size matrices, no heap. Shared by the host bench
 * (bench_eigen_block.cpp) and the Cortex-M7 image (tools/bench/m7cycle).
 * See bench_eigen_block.cpp for what it computes.
 */
#ifndef VPMS_PEER_EIGEN_BLOCK_HPP
#define VPMS_PEER_EIGEN_BLOCK_HPP

#include <Eigen/Core>

extern "C" {
#include "ud_problem.h"
}

namespace peer {

using Eigen::Matrix;

const int NMEAS = 3;

template <int N, int NM, int NMC, int NB, int NBC>
struct BlockKf {
    static const int NX = 9;
    static const int Q = 6;
    static const int NY = N - NX;
    static const int MF = NX + NM - NMC; /* first coupling Markov state */
    static const int BF = N - NBC;       /* first coupling constant */
    static_assert(NX + NM + NB == N, "shape");

    Matrix<double, N, N> P;
    Matrix<double, NX, NX> A;
    Matrix<double, NX, NMC> Bm;
    Matrix<double, NX, NBC> Bb;
    Matrix<double, NX, Q> G;
    Matrix<double, Q, 1> q1;
    Matrix<double, NM, 1> e, gq; /* Markov e_k and g_k^2 q_k */
    Matrix<double, NX, N> T;
    Matrix<double, N, NMEAS> H;
    double R[NMEAS], innov[NMEAS];
    Matrix<double, N, 1> K, Ph;

    /* model from p (same layout as ud.h), P = I; H, R filled by the caller */
    void load(const ud_problem_t &p)
    {
        const vpms_ud_model_t &m = p.m;
        for (int i = 0; i < NX; ++i) {
            for (int j = 0; j < NX; ++j) A(i, j) = m.phi_aa[i * NX + j];
            for (int j = 0; j < NMC; ++j) Bm(i, j) = m.phi_am[i * NMC + j];
            for (int j = 0; j < NBC; ++j) Bb(i, j) = m.phi_ab[i * NBC + j];
            for (int j = 0; j < Q; ++j) G(i, j) = m.gamma_a[i * Q + j];
        }
        for (int j = 0; j < Q; ++j) q1(j) = m.q1[j];
        for (int k = 0; k < NM; ++k) {
            e(k) = m.markov_phi[k];
            gq(k) = m.markov_gamma[k] * m.markov_gamma[k] * m.markov_q1[k];
        }
        P.setIdentity();
    }

    void time_update()
    {
        T.noalias() = A * P.template topRows<NX>();
        T.noalias() += Bm * P.template middleRows<NMC>(MF);
        T.noalias() += Bb * P.template bottomRows<NBC>();
        Matrix<double, NX, NX> paa;
        paa.noalias() = T.template leftCols<NX>() * A.transpose();
        paa.noalias() += T.template middleCols<NMC>(MF) * Bm.transpose();
        paa.noalias() += T.template rightCols<NBC>() * Bb.transpose();
        paa.noalias() += G * q1.asDiagonal() * G.transpose();
        /* y block: Markov rows and columns scaled, Markov noise on the diagonal */
        P.template block<NM, NY>(NX, NX) = e.asDiagonal() * P.template block<NM, NY>(NX, NX);
        P.template block<NY, NM>(NX, NX) = P.template block<NY, NM>(NX, NX) * e.asDiagonal();
        P.diagonal().template segment<NM>(NX) += gq;
        /* cross block from T, Markov columns scaled */
        P.template block<NX, NY>(0, NX) = T.template rightCols<NY>();
        P.template block<NX, NM>(0, NX) = P.template block<NX, NM>(0, NX) * e.asDiagonal();
        P.template block<NY, NX>(NX, 0) = P.template block<NX, NY>(0, NX).transpose();
        P.template topLeftCorner<NX, NX>() = paa;
    }

    double scalar(int s)
    {
        Ph.noalias() = P * H.col(s);
        const double alpha = H.col(s).dot(Ph) + R[s];
        K = Ph / alpha;
        P.noalias() -= K * Ph.transpose();
        return alpha;
    }

    void cycle()
    {
        time_update();
        for (int s = 0; s < NMEAS; ++s) {
            (void)scalar(s);
        }
    }
};

typedef BlockKf<51, 9, 6, 33, 21> Kf51; /* IMU2 shape */
typedef BlockKf<39, 6, 6, 24, 21> Kf39; /* IMU1 shape */

} // namespace peer

#endif
