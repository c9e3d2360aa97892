/* rng.c: xoshiro256** with splitmix64 seeding, normal and exponential variates, and a fast
 * table-based normal for per-sample sensor noise. */
#include "wim/sim/rng.h"

#include <math.h>

static uint64_t splitmix(uint64_t *x)
{
	uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

void wim_rng_seed(struct wim_rng *r, uint64_t seed)
{
	uint64_t x = seed;
	for (int i = 0; i < 4; i++)
		r->s[i] = splitmix(&x);
	r->has_spare = 0;
	r->spare = 0;
}

uint64_t wim_rng_derive(uint64_t seed, uint64_t purpose, uint64_t index)
{
	uint64_t x = seed ^ (purpose * 0xd6e8feb86659fd93ull);
	splitmix(&x);
	x ^= index * 0xa0761d6478bd642full;
	return splitmix(&x);
}

static inline uint64_t rotl(uint64_t x, int k)
{
	return (x << k) | (x >> (64 - k));
}

uint64_t wim_rng_u64(struct wim_rng *r)
{
	uint64_t *s = r->s;
	uint64_t result = rotl(s[1] * 5, 7) * 9;
	uint64_t t = s[1] << 17;
	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return result;
}

double wim_rng_uniform(struct wim_rng *r)
{
	return (double)(wim_rng_u64(r) >> 11) * 0x1.0p-53;
}

double wim_rng_range(struct wim_rng *r, double lo, double hi)
{
	return lo + (hi - lo) * wim_rng_uniform(r);
}

double wim_rng_normal(struct wim_rng *r)
{
	if (r->has_spare) {
		r->has_spare = 0;
		return r->spare;
	}
	double u, v, s;
	do {
		u = 2.0 * wim_rng_uniform(r) - 1.0;
		v = 2.0 * wim_rng_uniform(r) - 1.0;
		s = u * u + v * v;
	} while (s >= 1.0 || s == 0.0);
	double f = sqrt(-2.0 * log(s) / s);
	r->spare = v * f;
	r->has_spare = 1;
	return u * f;
}

double wim_rng_exponential(struct wim_rng *r, double mean)
{
	return -mean * log1p(-wim_rng_uniform(r));
}
