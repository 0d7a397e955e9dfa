/* 3-vectors, 3x3 matrices, quaternions. Conventions: see vmath.h.
 * Every function forms its result in locals and copies it out last, so
 * outputs may alias inputs. */
#include <math.h>

#include "vpms/vmath.h"

/* ---- 3-vectors ---------------------------------------------------------- */

void vpms_v3_copy(const double a[3], double out[3])
{
    out[0] = a[0];
    out[1] = a[1];
    out[2] = a[2];
}

void vpms_v3_zero(double out[3])
{
    out[0] = 0.0;
    out[1] = 0.0;
    out[2] = 0.0;
}

void vpms_v3_add(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] + b[0];
    out[1] = a[1] + b[1];
    out[2] = a[2] + b[2];
}

void vpms_v3_sub(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

void vpms_v3_scale(const double a[3], double s, double out[3])
{
    out[0] = s * a[0];
    out[1] = s * a[1];
    out[2] = s * a[2];
}

void vpms_v3_axpy(const double a[3], double s, const double b[3], double out[3])
{
    out[0] = a[0] + s * b[0];
    out[1] = a[1] + s * b[1];
    out[2] = a[2] + s * b[2];
}

double vpms_v3_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void vpms_v3_cross(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

double vpms_v3_norm(const double a[3])
{
    return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

int vpms_v3_isfinite(const double a[3])
{
    /* x - x is +0 for finite x and NaN otherwise (no fast-math: not folded);
     * branch-free, the same answer as three isfinite() */
    return ((a[0] - a[0]) + (a[1] - a[1]) + (a[2] - a[2])) == 0.0;
}

/* ---- 3x3 matrices ------------------------------------------------------- */

void vpms_m3_copy(const double a[3][3], double out[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[i][j] = a[i][j];
        }
    }
}

void vpms_m3_identity(double out[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[i][j] = (i == j) ? 1.0 : 0.0;
        }
    }
}

void vpms_m3_mul(const double a[3][3], const double b[3][3], double out[3][3])
{
    double r[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    vpms_m3_copy((const double (*)[3])r, out);
}

void vpms_m3_tmul(const double a[3][3], const double b[3][3], double out[3][3])
{
    double r[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
    vpms_m3_copy((const double (*)[3])r, out);
}

void vpms_m3_mult(const double a[3][3], const double b[3][3], double out[3][3])
{
    double r[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
        }
    }
    vpms_m3_copy((const double (*)[3])r, out);
}

void vpms_m3_transpose(const double a[3][3], double out[3][3])
{
    double r[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r[i][j] = a[j][i];
        }
    }
    vpms_m3_copy((const double (*)[3])r, out);
}

void vpms_m3_mul_v(const double a[3][3], const double v[3], double out[3])
{
    const double x = a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2];
    const double y = a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2];
    const double z = a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

void vpms_m3_tmul_v(const double a[3][3], const double v[3], double out[3])
{
    const double x = a[0][0] * v[0] + a[1][0] * v[1] + a[2][0] * v[2];
    const double y = a[0][1] * v[0] + a[1][1] * v[1] + a[2][1] * v[2];
    const double z = a[0][2] * v[0] + a[1][2] * v[1] + a[2][2] * v[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

void vpms_m3_skew(const double a[3], double out[3][3])
{
    const double x = a[0], y = a[1], z = a[2];
    out[0][0] = 0.0;
    out[0][1] = -z;
    out[0][2] = y;
    out[1][0] = z;
    out[1][1] = 0.0;
    out[1][2] = -x;
    out[2][0] = -y;
    out[2][1] = x;
    out[2][2] = 0.0;
}

void vpms_m3_exp(const double phi[3], double out[3][3])
{
    const double th2 = vpms_v3_dot(phi, phi);
    const double th = sqrt(th2);
    double s; /* sin(th)/th */
    double c; /* (1 - cos th)/th^2 = 2 sin^2(th/2)/th^2, no cancellation */
    if (th < 1e-4) {
        s = 1.0 - th2 / 6.0 + th2 * th2 / 120.0;
        c = 0.5 - th2 / 24.0 + th2 * th2 / 720.0;
    } else {
        const double sh = sin(0.5 * th);
        s = sin(th) / th;
        c = 2.0 * sh * sh / th2;
    }
    const double x = phi[0], y = phi[1], z = phi[2];
    /* E + s K + c K^2, K^2 = phi phi^T - th2 E */
    out[0][0] = 1.0 + c * (x * x - th2);
    out[0][1] = -s * z + c * x * y;
    out[0][2] = s * y + c * x * z;
    out[1][0] = s * z + c * x * y;
    out[1][1] = 1.0 + c * (y * y - th2);
    out[1][2] = -s * x + c * y * z;
    out[2][0] = -s * y + c * x * z;
    out[2][1] = s * x + c * y * z;
    out[2][2] = 1.0 + c * (z * z - th2);
}

void vpms_m3_log(const double a[3][3], double phi[3])
{
    double q[4];
    /* a = C(q) = M(q*): the Hamilton quaternion of a is q*. */
    vpms_q_from_m3(a, q);
    vpms_q_conj(q, q);
    vpms_q_log(q, phi);
}

void vpms_m3_r3(double angle_rad, double out[3][3])
{
    const double c = cos(angle_rad), s = sin(angle_rad);
    out[0][0] = c;
    out[0][1] = s;
    out[0][2] = 0.0;
    out[1][0] = -s;
    out[1][1] = c;
    out[1][2] = 0.0;
    out[2][0] = 0.0;
    out[2][1] = 0.0;
    out[2][2] = 1.0;
}

double vpms_m3_orth_error(const double a[3][3])
{
    double p[3][3];
    double e = 0.0;
    vpms_m3_tmul(a, a, p);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const double d = fabs(p[i][j] - ((i == j) ? 1.0 : 0.0));
            if (!(d <= e)) { /* also propagates NaN */
                e = d;
            }
        }
    }
    return e;
}

double vpms_m3_det(const double a[3][3])
{
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
         - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
         + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

int vpms_m3_isfinite(const double a[3][3])
{
    double acc = 0.0;
    for (int i = 0; i < 3; ++i) {
        acc += (a[i][0] - a[i][0]) + (a[i][1] - a[i][1]) + (a[i][2] - a[i][2]);
    }
    return acc == 0.0; /* see vpms_v3_isfinite */
}

double vpms_m3_angle_between(const double a[3][3], const double b[3][3])
{
    double d[3][3], phi[3];
    vpms_m3_tmul(a, b, d);
    vpms_m3_log((const double (*)[3])d, phi);
    return vpms_v3_norm(phi);
}

/* ---- quaternions -------------------------------------------------------- */

void vpms_q_mul(const double p[4], const double q[4], double out[4])
{
    const double w = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3];
    const double x = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2];
    const double y = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1];
    const double z = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0];
    out[0] = w;
    out[1] = x;
    out[2] = y;
    out[3] = z;
}

void vpms_q_conj(const double q[4], double out[4])
{
    out[0] = q[0];
    out[1] = -q[1];
    out[2] = -q[2];
    out[3] = -q[3];
}

double vpms_q_norm(const double q[4])
{
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

int vpms_q_normalize(const double q[4], double out[4])
{
    const double n = vpms_q_norm(q);
    if (!(n > 0.0) || !isfinite(n)) {
        out[0] = 1.0;
        out[1] = 0.0;
        out[2] = 0.0;
        out[3] = 0.0;
        return 0;
    }
    const double s = 1.0 / n;
    out[0] = q[0] * s;
    out[1] = q[1] * s;
    out[2] = q[2] * s;
    out[3] = q[3] * s;
    return 1;
}

/* (2 q0^2 - 1) E + 2 q q^T + 2 sign q0 K_q */
static void q_matrix(const double q[4], double sign, double m[3][3])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double d = 2.0 * w * w - 1.0;
    const double sw = 2.0 * sign * w;
    m[0][0] = d + 2.0 * x * x;
    m[0][1] = 2.0 * x * y - sw * z;
    m[0][2] = 2.0 * x * z + sw * y;
    m[1][0] = 2.0 * x * y + sw * z;
    m[1][1] = d + 2.0 * y * y;
    m[1][2] = 2.0 * y * z - sw * x;
    m[2][0] = 2.0 * x * z - sw * y;
    m[2][1] = 2.0 * y * z + sw * x;
    m[2][2] = d + 2.0 * z * z;
}

void vpms_q_to_m3(const double q[4], double c[3][3])
{
    q_matrix(q, -1.0, c);
}

void vpms_q_hamilton_m3(const double q[4], double m[3][3])
{
    q_matrix(q, 1.0, m);
}

void vpms_q_from_m3(const double c[3][3], double q[4])
{
    /* Hamilton quaternion h of M = c (Shepperd), then q = h*. The largest of
     * 4 w^2, 4 x^2, 4 y^2, 4 z^2 is taken from the diagonal to avoid
     * division by a small number. */
    const double tr = c[0][0] + c[1][1] + c[2][2];
    double h[4];
    if (tr >= c[0][0] && tr >= c[1][1] && tr >= c[2][2]) {
        const double r = sqrt(1.0 + tr);
        const double s = 0.5 / r;
        h[0] = 0.5 * r;
        h[1] = (c[2][1] - c[1][2]) * s;
        h[2] = (c[0][2] - c[2][0]) * s;
        h[3] = (c[1][0] - c[0][1]) * s;
    } else if (c[0][0] >= c[1][1] && c[0][0] >= c[2][2]) {
        const double r = sqrt(1.0 + c[0][0] - c[1][1] - c[2][2]);
        const double s = 0.5 / r;
        h[0] = (c[2][1] - c[1][2]) * s;
        h[1] = 0.5 * r;
        h[2] = (c[0][1] + c[1][0]) * s;
        h[3] = (c[0][2] + c[2][0]) * s;
    } else if (c[1][1] >= c[2][2]) {
        const double r = sqrt(1.0 - c[0][0] + c[1][1] - c[2][2]);
        const double s = 0.5 / r;
        h[0] = (c[0][2] - c[2][0]) * s;
        h[1] = (c[0][1] + c[1][0]) * s;
        h[2] = 0.5 * r;
        h[3] = (c[1][2] + c[2][1]) * s;
    } else {
        const double r = sqrt(1.0 - c[0][0] - c[1][1] + c[2][2]);
        const double s = 0.5 / r;
        h[0] = (c[1][0] - c[0][1]) * s;
        h[1] = (c[0][2] + c[2][0]) * s;
        h[2] = (c[1][2] + c[2][1]) * s;
        h[3] = 0.5 * r;
    }
    if (h[0] < 0.0) {
        h[0] = -h[0];
        h[1] = -h[1];
        h[2] = -h[2];
        h[3] = -h[3];
    }
    (void)vpms_q_normalize(h, h);
    vpms_q_conj(h, q);
}

void vpms_q_rotate(const double q[4], const double v[3], double out[3])
{
    /* C(q) v = v - 2 q0 (lambda x v) + 2 lambda x (lambda x v), a Hamilton
     * rotation by q* written without the matrix. */
    const double l[3] = { q[1], q[2], q[3] };
    double t[3], u[3];
    vpms_v3_cross(l, v, t);                 /* lambda x v */
    vpms_v3_scale(t, 2.0, t);
    vpms_v3_cross(l, t, u);                 /* 2 lambda x (lambda x v) */
    const double x = v[0] - q[0] * t[0] + u[0];
    const double y = v[1] - q[0] * t[1] + u[1];
    const double z = v[2] - q[0] * t[2] + u[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

void vpms_q_exp(const double phi[3], double q[4])
{
    const double th2 = vpms_v3_dot(phi, phi);
    const double th = sqrt(th2);
    double c, s; /* cos(th/2), sin(th/2)/th */
    if (th < 1e-5) {
        c = 1.0 - th2 / 8.0 + th2 * th2 / 384.0;
        s = 0.5 - th2 / 48.0;
    } else {
        c = cos(0.5 * th);
        s = sin(0.5 * th) / th;
    }
    q[0] = c;
    q[1] = s * phi[0];
    q[2] = s * phi[1];
    q[3] = s * phi[2];
}

void vpms_q_log(const double q[4], double phi[3])
{
    double w = q[0];
    double v[3] = { q[1], q[2], q[3] };
    if (w < 0.0) { /* q and -q are the same rotation: take |angle| <= pi */
        w = -w;
        vpms_v3_scale(v, -1.0, v);
    }
    const double vn = vpms_v3_norm(v);
    double k; /* angle / |v| */
    if (vn < 1e-8) {
        /* 2 atan(vn/w)/vn = (2/w)(1 - vn^2/(3 w^2)), w ~ 1 */
        k = (2.0 / w) * (1.0 - vn * vn / (3.0 * w * w));
    } else {
        k = 2.0 * atan2(vn, w) / vn;
    }
    vpms_v3_scale(v, k, phi);
}

void vpms_q_rate_m4(const double omega[3], double m[4][4])
{
    const double x = omega[0], y = omega[1], z = omega[2];
    m[0][0] = 0.0;
    m[0][1] = x;
    m[0][2] = y;
    m[0][3] = z;
    m[1][0] = -x;
    m[1][1] = 0.0;
    m[1][2] = z;
    m[1][3] = -y;
    m[2][0] = -y;
    m[2][1] = -z;
    m[2][2] = 0.0;
    m[2][3] = x;
    m[3][0] = -z;
    m[3][1] = y;
    m[3][2] = -x;
    m[3][3] = 0.0;
}
