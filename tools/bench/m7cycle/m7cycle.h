/* Bench image for the Cortex-M7 (QEMU mps2-an500): the UD filter cycle and its
 * Eigen peer, instructions counted by QEMU's -icount (see m7cycle.sh). */
#ifndef VPMS_M7CYCLE_H
#define VPMS_M7CYCLE_H

#include "ud_problem.h"

#ifdef __cplusplus
extern "C" {
#endif

void m7_puts(const char *s);
void m7_exit(int code);

/* Eigen peer (eigen_block_m7.cpp): shape 0 = IMU2 (n 51), 1 = IMU1 (n 39);
 * h: 3 rows of n, r: 3 variances. */
void eigen_block_m7_load(int shape, const ud_problem_t *p, const double *h, const double *r);
void eigen_block_m7_cycle(int shape);
double eigen_block_m7_p(int shape, int i, int j);

#ifdef __cplusplus
}
#endif

#endif
