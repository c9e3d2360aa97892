/* sensor.c: DAQ sensor parameters (noise, drift, quantisation, faults) and their YAML form.
 * The per-sample sensor arithmetic lives in the rig's inner loop (rig.c). */
#include "wim/sim/sensor.h"

#include <string.h>

#include "wim/stream.h"

void wim_sensor_params_default(struct wim_sensor_params *p)
{
	memset(p, 0, sizeof(*p));
	p->noise_kn = 0.02;
	p->drift_kn_sqrt_h = 0.05;
	p->temp_zero_kn = 0.1;
	p->quant_kn = 0.001;
	p->range_kn = 500.0;
	p->gap_noise_mm = 0.05;
	p->gap_quant_mm = 0.01;
	p->encoding = WIM_ENC_F32_KN;
	p->kn_per_count = 0.001;
}

int wim_sensor_params_parse(struct wim_yctx *c, const struct wim_ynode *n, struct wim_sensor_params *p)
{
	static const char *const encodings[] = { "f32", "i32", NULL };
	static const char *const kinds[] = { "dead", "stuck", "nan", "noisy", "offset", NULL };
	if (!n)
		return c->err;
	p->noise_kn = wim_y_num(c, n, "noise_kn", false, p->noise_kn, 0, 50);
	p->drift_kn_sqrt_h = wim_y_num(c, n, "drift_kn_sqrt_h", false, p->drift_kn_sqrt_h, 0, 50);
	p->temp_zero_kn = wim_y_num(c, n, "temp_zero_kn", false, p->temp_zero_kn, -50, 50);
	p->quant_kn = wim_y_num(c, n, "quant_kn", false, p->quant_kn, 0, 10);
	p->range_kn = wim_y_num(c, n, "range_kn", false, p->range_kn, 1, 1e5);
	p->gap_noise_mm = wim_y_num(c, n, "gap_noise_mm", false, p->gap_noise_mm, 0, 10);
	p->gap_quant_mm = wim_y_num(c, n, "gap_quant_mm", false, p->gap_quant_mm, 0, 10);
	int enc = wim_y_enum(c, n, "encoding", false, p->encoding == WIM_ENC_I32_COUNTS, encodings);
	p->encoding = enc == 1 ? WIM_ENC_I32_COUNTS : WIM_ENC_F32_KN;
	p->kn_per_count = wim_y_num(c, n, "kn_per_count", false, p->kn_per_count, 1e-9, 1);
	const struct wim_ynode *faults = wim_y_seq(c, n, "faults", false);
	if (faults) {
		if (faults->n > WIM_SENSOR_MAX_FAULTS)
			return wim_y_error(c, faults, "at most %d faults", WIM_SENSOR_MAX_FAULTS);
		p->n_faults = (int)faults->n;
		for (size_t i = 0; i < faults->n; i++) {
			const struct wim_ynode *f = faults->items[i];
			struct wim_sensor_fault *ft = &p->faults[i];
			wim_y_str(c, f, "channel", true, ft->channel, sizeof(ft->channel));
			ft->kind = (enum wim_fault_kind)wim_y_enum(c, f, "kind", true, 0, kinds);
			ft->from_s = wim_y_num(c, f, "from_s", false, 0, 0, 1e9);
			ft->to_s = wim_y_num(c, f, "to_s", false, 1e9, 0, 1e9);
			ft->value = wim_y_num(c, f, "value", false, ft->kind == WIM_FAULT_NOISY ? 10 : 0,
					      -1e4, 1e4);
			if (!c->err && ft->to_s <= ft->from_s)
				wim_y_error(c, f, "fault: to_s must be after from_s");
			wim_y_check_unused(c, f);
		}
	}
	wim_y_check_unused(c, n);
	return c->err;
}
