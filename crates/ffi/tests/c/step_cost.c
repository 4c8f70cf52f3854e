/* Time per step of every filter of gyroaid.h, for docs/c-api.md (not a test: run by hand).
 *
 *   cargo build --release -p gyroaid-ffi
 *   cc -std=c11 -O2 -I crates/ffi/include crates/ffi/tests/c/step_cost.c \
 *      target/release/libgyroaid_ffi.a -lm -lpthread -ldl -o step_cost && ./step_cost
 *
 * Each filter runs 10^7 steps on a precomputed input (a dependent chain: every step needs the
 * previous state, as in a control loop); prints ns per step and, on x86-64, TSC ticks per step.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#if defined(__x86_64__)
#include <x86intrin.h>
#define TICKS() __rdtsc()
#else
#define TICKS() 0ULL
#endif

#include "gyroaid.h"

#define N 10000000
#define M 4096

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static double gyro[M], alpha[M];

/* The default platform's models, from the Python package:
 *   gyroaid.Optimal().c_source("m4"), gyroaid.Optimal(gyro_only=True).c_source("m3") */
/* gyroaid optimal filter: axis x, objective rate, 4 states (rate, accel, gyro0, accel0.0), 2 measurements, 800 Hz. For gyroaid_optimal_init(&f, m4_t_s, m4_phi, m4_q, m4_h, m4_r, x0). */
static const double m4_t_s = 0.00125;
static const double m4_phi[16] = {
    1.0, 0.00125, 0.0, 0.0,
    0.0, 1.0, 0.0, 0.0,
    0.3247680933442231, 0.00021623105171473755, 0.6752319066557786, 0.0,
    0.0, 0.5440618722340036, 0.0, 0.4559381277659963,
};
static const double m4_q[16] = {
    2.4727088312122025e-7, 0.0002967250597454643, 3.2892528046630207e-8, 0.00011781086808683229,
    0.0002967250597454643, 0.47476009559274285, 3.530892824310846e-5, 0.14588376444263929,
    3.2892528046630207e-8, 3.530892824310846e-5, 4.629385521653948e-9, 1.5400724878568986e-5,
    0.00011781086808683229, 0.14588376444263929, 1.5400724878568986e-5, 0.05779044167202266,
};
static const double m4_h[8] = {
    0.0, 0.0, 1.0, 0.0,
    0.0, 0.0, 0.0, 1.0,
};
static const double m4_r[4] = {
    3.0461741978670865e-6, 0.0,
    0.0, 1.7310669160049992e-15,
};

/* gyroaid optimal filter: axis x, objective rate, 3 states (rate, accel, gyro0), 1 measurement, 800 Hz. For gyroaid_optimal_gyro_init(&f, m3_t_s, m3_phi, m3_q, m3_h, m3_r, x0). */
static const double m3_t_s = 0.00125;
static const double m3_phi[9] = {
    1.0, 0.00125, 0.0,
    0.0, 1.0, 0.0,
    0.3247680933442227, 0.00021623105171473736, 0.6752319066557773,
};
static const double m3_q[9] = {
    2.4727088312122025e-7, 0.0002967250597454643, 3.2892528046630187e-8,
    0.0002967250597454643, 0.47476009559274285, 3.530892824310844e-5,
    3.2892528046630187e-8, 3.530892824310844e-5, 4.629385521653941e-9,
};
static const double m3_h[3] = {
    0.0, 0.0, 1.0,
};
static const double m3_r[1] = {
    3.0461741978670865e-6,
};

static float gyrof[M], alphaf[M];

#define TIME(name, init, stepexpr, T)                                                       \
    do {                                                                                    \
        if ((init) != GYROAID_OK) { fprintf(stderr, "%s: init failed\n", name); return 1; } \
        volatile T sink = 0;                                                                \
        T acc = 0;                                                                          \
        double t0 = now();                                                                  \
        unsigned long long c0 = TICKS();                                                    \
        for (long i = 0; i < N; i++) { int j = (int)(i & (M - 1)); acc += (stepexpr); }     \
        unsigned long long c1 = TICKS();                                                    \
        double t1 = now();                                                                  \
        sink = acc;                                                                         \
        (void)sink;                                                                         \
        printf("%-28s %6.2f ns/step %7.1f TSC ticks/step\n", name, 1e9 * (t1 - t0) / N,     \
               (double)(c1 - c0) / N);                                                      \
    } while (0)

int main(void) {
    unsigned s = 1;
    for (int i = 0; i < M; i++) {
        s = s * 1664525u + 1013904223u;
        gyro[i] = 0.1 + 1e-3 * ((double)(s >> 8) / (1 << 24) - 0.5);
        alpha[i] = 1e-2 * ((double)(s & 0xffff) / 65536.0 - 0.5);
        gyrof[i] = (float)gyro[i];
        alphaf[i] = (float)alpha[i];
    }
    static gyroaid_kalman k;
    static gyroaid_kalman_f32 kf;
    static gyroaid_steady_kalman sk;
    static gyroaid_steady_kalman_f32 skf;
    static gyroaid_bias_kalman b;
    static gyroaid_bias_kalman_f32 bf;
    static gyroaid_butterworth bw2, bw4;
    static gyroaid_butterworth_f32 bw2f;
    static gyroaid_pt1 p;
    static gyroaid_pt1_f32 pf;
    static gyroaid_optimal o;
    static gyroaid_optimal_f32 of;
    static gyroaid_optimal_gyro og;
    static gyroaid_optimal_gyro_f32 ogf;
    const double T = 1.0 / 800, R = 3.05e-6, Q = 1.73e-3;
    TIME("kalman", gyroaid_kalman_init(&k, T, R, Q, 0.1), gyroaid_kalman_step(&k, gyro[j], alpha[j]), double);
    TIME("kalman_f32", gyroaid_kalman_f32_init(&kf, T, R, Q, 0.1f), gyroaid_kalman_f32_step(&kf, gyrof[j], alphaf[j]), float);
    TIME("steady_kalman", gyroaid_steady_kalman_init(&sk, T, R, Q, 0.1), gyroaid_steady_kalman_step(&sk, gyro[j], alpha[j]), double);
    TIME("steady_kalman_f32", gyroaid_steady_kalman_f32_init(&skf, T, R, Q, 0.1f), gyroaid_steady_kalman_f32_step(&skf, gyrof[j], alphaf[j]), float);
    TIME("bias_kalman", gyroaid_bias_kalman_init(&b, T, R, Q, 1e-9, 0.1), gyroaid_bias_kalman_step(&b, gyro[j], alpha[j]), double);
    TIME("bias_kalman_f32", gyroaid_bias_kalman_f32_init(&bf, T, R, Q, 1e-9, 0.1f), gyroaid_bias_kalman_f32_step(&bf, gyrof[j], alphaf[j]), float);
    TIME("butterworth order 2", gyroaid_butterworth_init(&bw2, 2, 50.0, 800.0, 0.1), gyroaid_butterworth_step(&bw2, gyro[j]), double);
    TIME("butterworth order 4", gyroaid_butterworth_init(&bw4, 4, 50.0, 800.0, 0.1), gyroaid_butterworth_step(&bw4, gyro[j]), double);
    TIME("butterworth_f32 order 2", gyroaid_butterworth_f32_init(&bw2f, 2, 50.0, 800.0, 0.1f), gyroaid_butterworth_f32_step(&bw2f, gyrof[j]), float);
    TIME("pt1", gyroaid_pt1_init(&p, 40.0, 800.0, 0.1), gyroaid_pt1_step(&p, gyro[j]), double);
    TIME("pt1_f32", gyroaid_pt1_f32_init(&pf, 40.0, 800.0, 0.1f), gyroaid_pt1_f32_step(&pf, gyrof[j]), float);
    TIME("optimal", gyroaid_optimal_init(&o, m4_t_s, m4_phi, m4_q, m4_h, m4_r, 0.1), gyroaid_optimal_step(&o, gyro[j], alpha[j]), double);
    TIME("optimal_f32", gyroaid_optimal_f32_init(&of, m4_t_s, m4_phi, m4_q, m4_h, m4_r, 0.1f), gyroaid_optimal_f32_step(&of, gyrof[j], alphaf[j]), float);
    TIME("optimal_gyro", gyroaid_optimal_gyro_init(&og, m3_t_s, m3_phi, m3_q, m3_h, m3_r, 0.1), gyroaid_optimal_gyro_step(&og, gyro[j]), double);
    TIME("optimal_gyro_f32", gyroaid_optimal_gyro_f32_init(&ogf, m3_t_s, m3_phi, m3_q, m3_h, m3_r, 0.1f), gyroaid_optimal_gyro_f32_step(&ogf, gyrof[j]), float);
    {
        /* The init (the Riccati solve), timed over 1000 calls. */
        double t0 = now();
        for (int i = 0; i < 1000; i++) gyroaid_optimal_init(&o, m4_t_s, m4_phi, m4_q, m4_h, m4_r, 0.1);
        printf("%-28s %6.1f us/init\n", "optimal init", 1e6 * (now() - t0) / 1000);
        t0 = now();
        volatile double c = gyroaid_optimal_crossover_hz(&o);
        printf("%-28s %6.1f us (%.3f Hz)\n", "optimal crossover_hz", 1e6 * (now() - t0), c);
    }
    return 0;
}
