/* bench_joint.c: cost of one sample of the joint model (ns per step) for a loaded joint, a
 * ringing one without load and an idle one at rest; the rig steps 2 lanes at 5 kHz for an
 * hour at >= 50x real time, so a loaded step must stay well under 1 us.
 * Usage: bench_joint [steps]   (default 2000000) */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "wim/sim/joint.h"

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* one sample as the rig does it: loads, step, read the load cells */
static double run(struct wim_joint *j, long steps, int n_loads, double *sink)
{
	double f[WIM_JOINT_MAX_BEARINGS];
	double t0 = now_s();
	for (long k = 0; k < steps; k++) {
		wim_joint_clear_loads(j);
		for (int l = 0; l < n_loads; l++)
			wim_joint_add_load(j, l % 3, 0.9 + 0.001 * (k % 1000) + 1.8 * (l / 3), 2e4 + (k % 7));
		wim_joint_step(j);
		wim_joint_bearing_forces(j, f);
		*sink += f[k % 6];
	}
	return (now_s() - t0) / steps * 1e9;
}

int main(int argc, char **argv)
{
	long steps = argc > 1 ? atol(argv[1]) : 2000000;
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	struct wim_joint *j;
	struct wim_diag d = { 0 };
	double t0 = now_s();
	if (wim_joint_create(&p, 5000.0, &j, &d)) {
		fprintf(stderr, "bench_joint: %s\n", d.msg);
		return 1;
	}
	double create_ms = (now_s() - t0) * 1e3;
	double sink = 0;
	double loaded1 = run(j, steps, 1, &sink);
	double loaded2 = run(j, steps, 2, &sink);
	double loaded6 = run(j, steps, 6, &sink);
	double ringing = run(j, 2000, 0, &sink); /* just after the loads: still vibrating */
	wim_joint_reset(j);
	double idle = run(j, steps, 0, &sink);
	printf("joint: %d DOF, create %.2f ms\n", wim_joint_n_dof(j), create_ms);
	printf("loaded step (1 tyre):        %7.1f ns\n", loaded1);
	printf("loaded step (2 tyres):       %7.1f ns\n", loaded2);
	printf("loaded step (6 tyres, 3 lamellae): %7.1f ns\n", loaded6);
	printf("ringing step (no load):      %7.1f ns\n", ringing);
	printf("idle step (at rest):         %7.1f ns\n", idle);
	printf("(checksum %g)\n", sink);
	wim_joint_free(j);
	return 0;
}
