/* vehicle_type.h: one shipped vehicle type (config/vehicles/NAME.yaml) at full payload for the
 * spectral tests, optionally with linear dampers; a failure to load fails the test. Include after
 * cmocka.h. */
#ifndef WIM_TEST_VEHICLE_TYPE_H
#define WIM_TEST_VEHICLE_TYPE_H

#include <stdbool.h>
#include <stdio.h>

#include "wim/sim/vehicle.h"
#include "wim_build_config.h"

static void load_type(const char *name, bool linear_damper, struct wim_veh_params *p, double *payload)
{
	char path[512], msg[800];
	struct wim_diag d = { 0 };
	snprintf(path, sizeof(path), "%s/config/vehicles/%s.yaml", WIM_SOURCE_ROOT, name);
	if (wim_veh_params_load(path, p, &d))
		fail_msg("%s: %s", name, wim_diag_format(&d, msg, sizeof(msg)));
	for (int b = 0; b < p->n_bodies; b++)
		payload[b] = p->bodies[b].payload_max_kg; /* loaded, as the dynamic-load floor */
	if (linear_damper)
		for (int i = 0; i < p->n_axles; i++)
			p->axles[i].susp_pc_s_m = p->axles[i].susp_pr_s_m = 0;
}

#endif
