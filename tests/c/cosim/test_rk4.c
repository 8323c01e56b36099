/* Host test of emulator/cosim/_rk4.c (built under ASan+UBSan by mk/cosim-rk4.mk).
 * Independent references: for xdot = lambda x + u + xi the RK4 step is a closed-form polynomial
 * in z = lambda dt; argument checks; a failing right-hand side leaves x unchanged. */
#include <math.h>
#include <stdio.h>

#include "_rk4.h"

static unsigned long passed, failed;

#define CHECK(cond)                                                                            \
    do {                                                                                       \
        if (cond) {                                                                            \
            passed++;                                                                          \
        } else {                                                                               \
            failed++;                                                                          \
            printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond);                             \
        }                                                                                      \
    } while (0)

/* p[0] = lambda; two independent scalar states sharing it, u and xi per state. */
static int linear(const double *x, const double *u, const double *xi, const double *p,
                  double *xdot)
{
    xdot[0] = p[0] * x[0] + u[0] + xi[0];
    xdot[1] = p[0] * x[1] + u[1] + xi[1];
    return 0;
}

static int calls;

/* Fails on its third call (k3), as a plant whose mass matrix is singular there. */
static int fails_third(const double *x, const double *u, const double *xi, const double *p,
                       double *xdot)
{
    (void)u;
    (void)xi;
    (void)p;
    xdot[0] = x[0];
    return ++calls == 3 ? -7 : 0;
}

static void test_linear(void)
{
    const double lambda = -3.0, dt = 0.05;
    const double p[1] = {lambda};
    const double u[2] = {0.0, 1.0};
    /* xi0, xim, xi1 rows of two values: zero for state 0, constant 0.5 for state 1. */
    const double xi[6] = {0.0, 0.5, 0.0, 0.5, 0.0, 0.5};
    double x[2] = {2.0, -1.0};
    const double z = lambda * dt;
    const double growth = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    /* Constant forcing c: RK4 of x' = lambda x + c maps x to x_eq + growth (x - x_eq). */
    const double c = 1.5, x_eq = -c / lambda;
    double want0 = 2.0, want1 = -1.0;
    int k;
    for (k = 0; k < 20; ++k) {
        CHECK(wncs_rk4_step(linear, p, 2u, x, u, xi, 2u, dt) == 0);
        want0 *= growth;
        want1 = x_eq + growth * (want1 - x_eq);
    }
    CHECK(fabs(x[0] - want0) <= 1e-14 * fabs(want0));
    CHECK(fabs(x[1] - want1) <= 1e-14 * fabs(want1));
}

static void test_arguments(void)
{
    const double p[1] = {1.0};
    const double u[2] = {0.0, 0.0};
    const double xi[6] = {0.0};
    double x[2] = {1.0, 1.0};
    CHECK(wncs_rk4_step(NULL, p, 2u, x, u, xi, 2u, 0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, NULL, u, xi, 2u, 0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, NULL, xi, 2u, 0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, u, NULL, 2u, 0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 0u, x, u, xi, 2u, 0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, WNCS_RK4_MAX_STATES + 1u, x, u, xi, 2u, 0.1) ==
          WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, u, xi, 0u, 0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, u, xi, 2u, 0.0) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, u, xi, 2u, -0.1) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, u, xi, 2u, INFINITY) == WNCS_RK4_E_ARG);
    CHECK(wncs_rk4_step(linear, p, 2u, x, u, xi, 2u, NAN) == WNCS_RK4_E_ARG);
    CHECK(x[0] == 1.0 && x[1] == 1.0);
}

static void test_failure_leaves_x(void)
{
    const double u[1] = {0.0};
    const double xi[3] = {0.0};
    double x[1] = {0.25};
    calls = 0;
    CHECK(wncs_rk4_step(fails_third, NULL, 1u, x, u, xi, 1u, 0.1) == -7);
    CHECK(calls == 3);
    CHECK(x[0] == 0.25);
}

int main(void)
{
    test_linear();
    test_arguments();
    test_failure_leaves_x();
    printf("%lu passed, %lu failed\n", passed, failed);
    return failed == 0u ? 0 : 1;
}
