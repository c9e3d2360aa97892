/* wim/sim/rng.h: the rig's deterministic random numbers (xoshiro256**, seeded by splitmix64),
 * so that the same seed gives byte-identical captures on every machine. Streams are derived
 * per purpose (vehicle i's road, lane 2's sensor noise) so that adding one vehicle does not
 * reshuffle everything else. */
#ifndef WIM_SIM_RNG_H
#define WIM_SIM_RNG_H

#include <stdint.h>

struct wim_rng {
	uint64_t s[4];
	double spare;
	int has_spare;
};

void wim_rng_seed(struct wim_rng *r, uint64_t seed);
/* A seed for sub-stream `purpose`/`index` of a master seed. */
uint64_t wim_rng_derive(uint64_t seed, uint64_t purpose, uint64_t index);
uint64_t wim_rng_u64(struct wim_rng *r);
double wim_rng_uniform(struct wim_rng *r); /* [0, 1) */
double wim_rng_range(struct wim_rng *r, double lo, double hi);
double wim_rng_normal(struct wim_rng *r); /* N(0, 1), polar method */
double wim_rng_exponential(struct wim_rng *r, double mean);
#endif
