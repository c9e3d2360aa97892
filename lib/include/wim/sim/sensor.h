/* wim/sim/sensor.h: what the DAQ makes of the true bearing forces and gap width: noise, slow
 * zero drift, a temperature-driven zero shift, quantisation, saturation, and injected faults
 * (dead, stuck, NaN, noisy channels) for the tests of the correction stage's channel health. */
#ifndef WIM_SIM_SENSOR_H
#define WIM_SIM_SENSOR_H

#include "wim/meta.h"
#include "wim/sim/rng.h"
#include "wim/yamldoc.h"

#define WIM_SENSOR_MAX_FAULTS 16

enum wim_fault_kind {
	WIM_FAULT_DEAD = 0, /* reads a constant 0 */
	WIM_FAULT_STUCK = 1, /* holds the value it had when the fault began */
	WIM_FAULT_NAN = 2, /* NaN samples */
	WIM_FAULT_NOISY = 3, /* noise multiplied by `value` */
	WIM_FAULT_OFFSET = 4, /* a zero jump of `value` kN */
};

struct wim_sensor_fault {
	char channel[WIM_NAME_LEN];
	enum wim_fault_kind kind;
	double from_s, to_s; /* scenario time */
	double value;
};

struct wim_sensor_params {
	double noise_kn; /* white noise, standard deviation */
	double drift_kn_sqrt_h; /* zero random walk: standard deviation after one hour */
	double temp_zero_kn; /* amplitude of the zero shift that follows the gap (temperature) cycle */
	double quant_kn; /* quantisation step, 0 for none */
	double range_kn; /* saturation at ±range */
	double gap_noise_mm;
	double gap_quant_mm;
	int encoding; /* WIM_ENC_F32_KN or WIM_ENC_I32_COUNTS */
	double kn_per_count; /* scale of int32 counts */
	int n_faults;
	struct wim_sensor_fault faults[WIM_SENSOR_MAX_FAULTS];
};

void wim_sensor_params_default(struct wim_sensor_params *p);
int wim_sensor_params_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_sensor_params *ret);

#endif
