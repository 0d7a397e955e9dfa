/* WGS-84 geodesy and normal gravity. Model and ranges: see geodesy.h. */
#include <math.h>
#include <stddef.h>

#include "vpms/geodesy.h"
#include "vpms/vmath.h"

#define GEO_PI 3.14159265358979323846
/* Largest |h| vpms_geo_to_ecef accepts, m. */
#define GEO_MAX_H_M 1.0e7
/* Bowring iterations (cubic convergence; 3 reach rounding level). */
#define GEO_BOWRING_ITERS 3

void vpms_geo_earth_rate_ecef(double u_ecef[3])
{
    u_ecef[0] = 0.0;
    u_ecef[1] = 0.0;
    u_ecef[2] = VPMS_EARTH_RATE_RAD_S;
}

vpms_status_t vpms_geo_to_ecef(const double llh[3], double r_ecef[3])
{
    if (llh == NULL || r_ecef == NULL) {
        return VPMS_E_NULL;
    }
    if (!vpms_v3_isfinite(llh)) {
        return VPMS_E_NONFINITE;
    }
    if (fabs(llh[0]) > 0.5 * GEO_PI || fabs(llh[2]) > GEO_MAX_H_M) {
        return VPMS_E_RANGE;
    }
    const double sl = sin(llh[0]), cl = cos(llh[0]);
    const double so = sin(llh[1]), co = cos(llh[1]);
    const double n = VPMS_WGS84_A / sqrt(1.0 - VPMS_WGS84_E2 * sl * sl);
    const double h = llh[2];
    r_ecef[0] = (n + h) * cl * co;
    r_ecef[1] = (n + h) * cl * so;
    r_ecef[2] = (n * (1.0 - VPMS_WGS84_E2) + h) * sl;
    return VPMS_OK;
}

static vpms_status_t check_radius(const double r[3])
{
    if (r == NULL) {
        return VPMS_E_NULL;
    }
    if (!vpms_v3_isfinite(r)) {
        return VPMS_E_NONFINITE;
    }
    const double rn2 = vpms_v3_dot(r, r); /* squared: no square root */
    if (!(rn2 >= VPMS_GEO_MIN_RADIUS_M * VPMS_GEO_MIN_RADIUS_M
          && rn2 <= VPMS_GEO_MAX_RADIUS_M * VPMS_GEO_MAX_RADIUS_M)) {
        return VPMS_E_RANGE;
    }
    return VPMS_OK;
}

/* Geodetic sin/cos of latitude, sin/cos of longitude and height of r, with no
 * trigonometric calls (Bowring on unit vectors). r must have passed check_radius.
 * w_out (may be NULL): sqrt(1 - e^2 sin^2 phi), shared with the normal gravity.
 * Each iteration takes the unnormalised (cos, sin) of phi straight into the
 * reduced latitude (one square root, one division); phi is normalised once. */
static void geodetic_sc(const double r[3], double *sphi, double *cphi, double *slam,
                        double *clam, double *h, double *w_out)
{
    const double a = VPMS_WGS84_A, b = VPMS_WGS84_B, e2 = VPMS_WGS84_E2;
    const double ep2 = e2 / (1.0 - e2);
    const double p = sqrt(r[0] * r[0] + r[1] * r[1]);
    const double z = r[2];
    if (p > 0.0) {
        const double ip = 1.0 / p;
        *clam = r[0] * ip;
        *slam = r[1] * ip;
    } else {
        *clam = 1.0;
        *slam = 0.0;
    }
    /* reduced latitude beta: tan beta = a z / (b p) */
    double cb = b * p, sb = a * z;
    double inb = 1.0 / sqrt(cb * cb + sb * sb);
    cb *= inb;
    sb *= inb;
    double num = z, den = p;
    for (int i = 0; i < GEO_BOWRING_ITERS; ++i) {
        num = z + ep2 * b * sb * sb * sb;
        den = p - e2 * a * cb * cb * cb;
        if (i + 1 < GEO_BOWRING_ITERS) {
            /* tan beta = (1 - f) tan phi = (b / a) tan phi = (b num) / (a den) */
            cb = a * den;
            sb = b * num;
            inb = 1.0 / sqrt(cb * cb + sb * sb);
            cb *= inb;
            sb *= inb;
        }
    }
    const double inp = 1.0 / sqrt(num * num + den * den);
    const double sp = num * inp, cp = den * inp;
    const double w = sqrt(1.0 - e2 * sp * sp);
    *sphi = sp;
    *cphi = cp;
    *h = p * cp + z * sp - a * w;
    if (w_out != NULL) {
        *w_out = w;
    }
}

vpms_status_t vpms_geo_from_ecef(const double r_ecef[3], double llh[3])
{
    const vpms_status_t st = check_radius(r_ecef);
    if (st != VPMS_OK) {
        return st;
    }
    if (llh == NULL) {
        return VPMS_E_NULL;
    }
    double sp, cp, sl, cl, h;
    geodetic_sc(r_ecef, &sp, &cp, &sl, &cl, &h, NULL);
    llh[0] = atan2(sp, cp);
    llh[1] = atan2(r_ecef[1], r_ecef[0]);
    if (r_ecef[0] == 0.0 && r_ecef[1] == 0.0) {
        llh[1] = 0.0;
    }
    llh[2] = h;
    return VPMS_OK;
}

vpms_status_t vpms_geo_ned_to_ecef(double lat_rad, double lon_rad, double c[3][3])
{
    if (c == NULL) {
        return VPMS_E_NULL;
    }
    if (!isfinite(lat_rad) || !isfinite(lon_rad)) {
        return VPMS_E_NONFINITE;
    }
    const double sp = sin(lat_rad), cp = cos(lat_rad);
    const double sl = sin(lon_rad), cl = cos(lon_rad);
    /* columns: North, East, Down */
    c[0][0] = -sp * cl;
    c[1][0] = -sp * sl;
    c[2][0] = cp;
    c[0][1] = -sl;
    c[1][1] = cl;
    c[2][1] = 0.0;
    c[0][2] = -cp * cl;
    c[1][2] = -cp * sl;
    c[2][2] = -sp;
    return VPMS_OK;
}

/* gamma from sin^2(lat), w = sqrt(1 - e^2 sin^2(lat)) and h, no argument checks. */
static double normal_gravity_s2w(double s2, double w, double h)
{
    const double a = VPMS_WGS84_A, f = VPMS_WGS84_F;
    const double k = (VPMS_WGS84_B * VPMS_WGS84_GAMMA_P) / (VPMS_WGS84_A * VPMS_WGS84_GAMMA_E) - 1.0;
    const double g0 = VPMS_WGS84_GAMMA_E * (1.0 + k * s2) / w;
    return g0 * (1.0 - 2.0 / a * (1.0 + f + VPMS_WGS84_M - 2.0 * f * s2) * h + (3.0 / (a * a)) * h * h);
}

double vpms_geo_normal_gravity(double lat_rad, double h_m)
{
    if (!isfinite(lat_rad) || !isfinite(h_m) || fabs(h_m) > VPMS_GEO_GRAVITY_MAX_H_M) {
        return (double)NAN;
    }
    const double s = sin(lat_rad);
    return normal_gravity_s2w(s * s, sqrt(1.0 - VPMS_WGS84_E2 * s * s), h_m);
}

vpms_status_t vpms_geo_gravity_ecef(const double r_ecef[3], double g_ecef[3])
{
    const vpms_status_t st = check_radius(r_ecef);
    if (st != VPMS_OK) {
        return st;
    }
    if (g_ecef == NULL) {
        return VPMS_E_NULL;
    }
    double sp, cp, sl, cl, h, w;
    geodetic_sc(r_ecef, &sp, &cp, &sl, &cl, &h, &w);
    if (!(fabs(h) <= VPMS_GEO_GRAVITY_MAX_H_M)) {
        return VPMS_E_RANGE;
    }
    const double g = normal_gravity_s2w(sp * sp, w, h);
    /* along the downward ellipsoidal normal -(cp cl, cp sl, sp) */
    g_ecef[0] = -g * cp * cl;
    g_ecef[1] = -g * cp * sl;
    g_ecef[2] = -g * sp;
    return VPMS_OK;
}
