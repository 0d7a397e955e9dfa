/**
 * @file geodesy.h
 * @brief WGS-84 constants, geodetic <-> Earth-fixed (ECS) conversion, Earth
 *        rate and normal gravity.
 *
 * ECS is the Greenwich Earth-fixed frame of the paper (xi in the equator at
 * Greenwich, zeta along the Earth's rotation axis), i.e. WGS-84 ECEF.
 * Geodetic coordinates are `double llh[3]` = {latitude rad, longitude rad,
 * ellipsoidal height m}.
 *
 * Gravity model (g_N of eq. 4.1): WGS-84 normal gravity. Magnitude from
 * Somigliana's closed formula on the ellipsoid with the standard second-order
 * height correction (NIMA TR8350.2 eq. 4-3):
 *   gamma(phi, h) = gamma0(phi) [1 - 2/a (1 + f + m - 2 f sin^2 phi) h + 3 h^2/a^2],
 * directed along the downward ellipsoidal normal at the point (the deflection
 * of the normal-gravity vector off the ellipsoidal normal above the surface,
 * < 1e-8 rad per 100 m, is neglected). It is gravitation plus the centrifugal
 * term, which is what the relative-motion equation U' = -2u x U + A n + g_N
 * needs. It is smooth in R (no iteration switches), valid for |h| < 20 km.
 */
#ifndef VPMS_GEODESY_H
#define VPMS_GEODESY_H

#include "vpms/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VPMS_WGS84_A        6378137.0                /**< semi-major axis, m */
#define VPMS_WGS84_F        (1.0 / 298.257223563)    /**< flattening */
#define VPMS_WGS84_B        (VPMS_WGS84_A * (1.0 - VPMS_WGS84_F)) /**< semi-minor axis, m */
#define VPMS_WGS84_E2       (VPMS_WGS84_F * (2.0 - VPMS_WGS84_F)) /**< first eccentricity squared */
#define VPMS_WGS84_GM       3.986004418e14           /**< geocentric gravitational constant, m^3/s^2 */
#define VPMS_EARTH_RATE_RAD_S 7.292115e-5            /**< u0, Earth rotation rate, rad/s */
#define VPMS_WGS84_GAMMA_E  9.7803253359             /**< normal gravity at the equator, m/s^2 */
#define VPMS_WGS84_GAMMA_P  9.8321849378             /**< normal gravity at the poles, m/s^2 */
/** m = u0^2 a^2 b / GM (NIMA TR8350.2) */
#define VPMS_WGS84_M        0.00344978650684

/** Points closer to the Earth's centre than this are rejected (VPMS_E_RANGE). */
#define VPMS_GEO_MIN_RADIUS_M 1.0e6
/** Points farther than this are rejected (VPMS_E_RANGE). */
#define VPMS_GEO_MAX_RADIUS_M 1.0e8
/** Heights accepted by the gravity functions, |h| <= this (VPMS_E_RANGE). */
#define VPMS_GEO_GRAVITY_MAX_H_M 1.0e5

/** u = (0, 0, u0): the Earth rate vector in ECS, rad/s. */
void vpms_geo_earth_rate_ecef(double u_ecef[3]);

/**
 * @brief Geodetic -> ECS position.
 * @param llh  {lat rad in [-pi/2, pi/2], lon rad (any finite), h m}
 * @param r_ecef output, m
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE if llh has NaN/Inf;
 *         VPMS_E_RANGE if |lat| > pi/2 or |h| > 1e7 m. Output untouched on error.
 */
vpms_status_t vpms_geo_to_ecef(const double llh[3], double r_ecef[3]);

/**
 * @brief ECS position -> geodetic (lat, lon in (-pi, pi], h).
 *
 * Bowring's iteration on the reduced latitude, run a fixed 3 times (cubic
 * convergence: ~1e-16 rad for |h| up to thousands of km), height from the
 * stable form h = p cos(lat) + z sin(lat) - a sqrt(1 - e^2 sin^2 lat).
 * On the polar axis the longitude is returned as 0.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE if |r| is
 *         outside [VPMS_GEO_MIN_RADIUS_M, VPMS_GEO_MAX_RADIUS_M].
 */
vpms_status_t vpms_geo_from_ecef(const double r_ecef[3], double llh[3]);

/**
 * @brief c_ned_to_ecef: columns are the North, East, Down unit vectors at
 *        geodetic (lat, lon), in ECS (ECS = C * NED).
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE.
 */
vpms_status_t vpms_geo_ned_to_ecef(double lat_rad, double lon_rad, double c_ned_to_ecef[3][3]);

/**
 * @brief Normal-gravity magnitude gamma(lat, h), m/s^2 (model above).
 * @return the magnitude; NaN if an argument is not finite or |h| is beyond
 *         VPMS_GEO_GRAVITY_MAX_H_M.
 */
double vpms_geo_normal_gravity(double lat_rad, double h_m);

/**
 * @brief Normal-gravity vector g_N at an ECS position (model above), m/s^2,
 *        in ECS. This is the g_N the mechanisation and the simulators use.
 * @return VPMS_OK; VPMS_E_NULL; VPMS_E_NONFINITE; VPMS_E_RANGE if |r| is
 *         outside [VPMS_GEO_MIN_RADIUS_M, VPMS_GEO_MAX_RADIUS_M] or |h| >
 *         VPMS_GEO_GRAVITY_MAX_H_M. Output untouched on error.
 */
vpms_status_t vpms_geo_gravity_ecef(const double r_ecef[3], double g_ecef[3]);

#ifdef __cplusplus
}
#endif

#endif /* VPMS_GEODESY_H */
