/* Embedding the navctl tracker: one caller-owned state, configure once, step every tick. */
#include <stdio.h>
#include "mfac.h"

static mfac_t tracker; /* caller-owned state (about 33 kB at the default capacity) */

/* Your robot's I/O: here a toy first-order plant stands in for the sensor and actuator. */
static double plant_y = 0.0;
static double read_output(void) { return plant_y; }
static void write_command(double u) { plant_y = 0.6 * plant_y + 0.5 * u; }

int main(void)
{
    mfac_config_t cfg;
    mfac_config_default(&cfg);          /* SPEC defaults */
    cfg.law = MFAC_LAW_EXPONENTIAL;
    cfg.K = 100;                        /* steps per repetition of the task */
    navctl_status_t s = mfac_configure(&tracker, &cfg);
    if (s != NAVCTL_OK) { printf("config: %s\n", navctl_status_str(s)); return 2; }

    for (int lap = 1; lap <= 20; ++lap) {
        plant_y = 0.0;                  /* ILC: the same initial condition every lap */
        for (uint32_t k = 1; k <= cfg.K; ++k) {
            double yd_next = (k < 50) ? 0.5 : -0.5;   /* reference yd[k+1] */
            double u;
            s = mfac_step(&tracker, read_output(), yd_next, &u);
            if (s != NAVCTL_OK) u = 0.0;              /* safe command on any error */
            write_command(u);
        }
        mfac_end_iteration(&tracker, read_output());
        double mse, max_e;
        mfac_last_metrics(&tracker, &mse, &max_e);
        printf("lap %2d  mse %.3e  max|e| %.3e\n", lap, mse, max_e);
    }
    return 0;
}
