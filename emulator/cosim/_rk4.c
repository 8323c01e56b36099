/* One classical RK4 step with a C right-hand side: see _rk4.h. */
#include "_rk4.h"

#include <math.h>

int wncs_rk4_step(wncs_rhs_fn f, const double *p, size_t n_x, double *x, const double *u,
                  const double *xi, size_t n_xi, double dt)
{
    double k1[WNCS_RK4_MAX_STATES], k2[WNCS_RK4_MAX_STATES];
    double k3[WNCS_RK4_MAX_STATES], k4[WNCS_RK4_MAX_STATES];
    double xs[WNCS_RK4_MAX_STATES];
    const double *xi0, *xim, *xi1;
    double half_dt, sixth_dt;
    size_t i;
    int rc;

    if (f == NULL || x == NULL || u == NULL || xi == NULL || n_x == 0u ||
        n_x > WNCS_RK4_MAX_STATES || n_xi == 0u || !(dt > 0.0) || !isfinite(dt)) {
        return WNCS_RK4_E_ARG;
    }
    xi0 = xi;
    xim = xi + n_xi;
    xi1 = xi + 2u * n_xi;
    /* As the engine computes them: 0.5 * dt and dt / 6.0. */
    half_dt = 0.5 * dt;
    sixth_dt = dt / 6.0;

    rc = f(x, u, xi0, p, k1);
    if (rc != 0) {
        return rc;
    }
    for (i = 0u; i < n_x; ++i) {
        xs[i] = x[i] + half_dt * k1[i];
    }
    rc = f(xs, u, xim, p, k2);
    if (rc != 0) {
        return rc;
    }
    for (i = 0u; i < n_x; ++i) {
        xs[i] = x[i] + half_dt * k2[i];
    }
    rc = f(xs, u, xim, p, k3);
    if (rc != 0) {
        return rc;
    }
    for (i = 0u; i < n_x; ++i) {
        xs[i] = x[i] + dt * k3[i];
    }
    rc = f(xs, u, xi1, p, k4);
    if (rc != 0) {
        return rc;
    }
    /* numpy's order: ((k1 + 2 k2) + 2 k3) + k4, times dt/6, plus x. */
    for (i = 0u; i < n_x; ++i) {
        x[i] = x[i] + sixth_dt * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
    }
    return 0;
}
