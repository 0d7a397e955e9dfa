/* Footprint unit: the static state of the two UD filters a firmware image holds
 * (make cross sizes it). IMU2 filter: 51 states; IMU1 filter: 39 states. The
 * update scratch is shared: both filters run in the same task, one at a time,
 * and nothing lives in the scratch between calls. Sized for the larger filter
 * with the system's dynamic block (9 navigation states, 6 white noises). */
#include "vpms/ud.h"

#define FP_NX 9
#define FP_Q 6

double vpms_fp_ud_imu2_storage[VPMS_UD_PACKED_LEN(51)];
double vpms_fp_ud_imu1_storage[VPMS_UD_PACKED_LEN(39)];
vpms_ud_t vpms_fp_ud_imu2;
vpms_ud_t vpms_fp_ud_imu1;
double vpms_fp_ud_work[VPMS_UD_WORK_LEN(51, FP_NX, FP_Q)];
