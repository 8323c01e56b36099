/* The quadrotor's right-hand side (thesis eq. 6.1) in C for the engine's RK4: see _rk4.h. */
#include "_rk4.h"

#include <math.h>

/* Written as plants/quadrotor.py Quadrotor._f_point, operation by operation and in the same
 * order (C evaluates a - b - c as (a - b) - c, as Python does), compiled with
 * -ffp-contract=off -fno-builtin (no fused multiply-add, no sin/cos merged into sincos), so the
 * two agree bit for bit (tests/cosim/test_c_rk4.py). */
int wncs_quadrotor_xdot(const double *x, const double *u, const double *xi, const double *p,
                        double *xdot)
{
    const double k_l = p[0], m_q = p[1], a_0 = p[2], b = p[3], a_1 = p[4], a_2 = p[5];
    const double k_dtx = p[6], k_dtz = p[7], g = p[8], d = p[9], k_ay = p[10], j_qy = p[11];
    const double sqrt2 = p[12];
    const double th = x[0], vx = x[1], vz = x[2], q = x[3], wf = x[4], wr = x[5];
    const double lift = 2.0 * k_l * (wf * wf + wr * wr);

    xdot[0] = q;
    xdot[1] = (sin(th) * lift - (vx - xi[0]) * k_dtx) / m_q;
    xdot[2] = (cos(th) * lift - (vz - xi[1]) * k_dtz - g * m_q) / m_q;
    xdot[3] = (sqrt2 * d * k_l * (wr * wr - wf * wf) - q * k_ay) / j_qy;
    xdot[4] = -a_0 + b * u[0] - a_1 * wf - a_2 * (wf * wf);
    xdot[5] = -a_0 + b * u[1] - a_1 * wr - a_2 * (wr * wr);
    return 0;
}
