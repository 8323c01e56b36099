/* One classical RK4 step of a plant whose right-hand side is C (emulator/cosim/_rk4.c).
 *
 * The co-simulation engine (emulator/cosim/engine.py) integrates the plant over each step with
 * the plant's actuators held; for a plant with a C right-hand side (e.g. the crane's generated
 * plants/crane/_rhs.c) the four evaluations and the combination run here in one call instead of
 * about twenty numpy operations. The arithmetic is the engine's Python RK4 operation by operation
 * (compiled with -ffp-contract=off: no fused multiply-add), so both give the same bits. */
#ifndef WNCS_RK4_H
#define WNCS_RK4_H

#include <stddef.h>

/* Largest state dimension (the stages live on the stack: no dynamic memory). */
#define WNCS_RK4_MAX_STATES 64

/* Invalid arguments (NULL pointer, n_x of 0 or above WNCS_RK4_MAX_STATES, n_xi of 0, dt not a
 * positive finite number). */
#define WNCS_RK4_E_ARG (-1000)

/* xdot = f(x, u, xi; p). Returns 0, or nonzero where it cannot answer (xdot then unspecified). */
typedef int (*wncs_rhs_fn)(const double *x, const double *u, const double *xi, const double *p,
                           double *xdot);

/* x <- x + dt/6 (k1 + 2 k2 + 2 k3 + k4), with k1 = f(x, u, xi0), k2 = f(x + dt/2 k1, u, xim),
 * k3 = f(x + dt/2 k2, u, xim), k4 = f(x + dt k3, u, xi1).
 * Pre: f non-NULL; x[n_x] writable; u as f reads it; xi points to three consecutive rows of n_xi
 *      values: xi0 (at t), xim (at t + dt/2), xi1 (at t + dt); p as f reads it (may be NULL if f
 *      reads none); 0 < n_x <= WNCS_RK4_MAX_STATES; n_xi > 0; dt > 0 and finite; x does not
 *      alias u, xi or p.
 * Returns 0 (x advanced), WNCS_RK4_E_ARG, or the first nonzero code of f (x unchanged).
 * Cost: four calls of f and 14 n_x floating-point operations, no allocation, re-entrant. */
int wncs_rk4_step(wncs_rhs_fn f, const double *p, size_t n_x, double *x, const double *u,
                  const double *xi, size_t n_xi, double dt);

/* The quadrotor of thesis eq. 6.1 (emulator/cosim/_quadrotor_rhs.c), as a wncs_rhs_fn.
 * Pre: x[6] = (theta, v_x, v_z, q, omega_f, omega_r), u[2], xi[2], xdot[6] writable, p[13] =
 *      (K_l, m_q, a_0, b, a_1, a_2, k_dtx, k_dtz, g, d, k_ay, J_qy, sqrt(2)) (the order of
 *      emulator/cosim/c_rk4.py QUADROTOR_PARAMS). Returns 0. No allocation, re-entrant. */
int wncs_quadrotor_xdot(const double *x, const double *u, const double *xi, const double *p,
                        double *xdot);

#endif
