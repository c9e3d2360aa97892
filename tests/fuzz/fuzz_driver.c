/* fuzz_driver.c: a main() for fuzz targets in builds without libFuzzer: replays every file
 * given on the command line, then a deterministic series of mutations of them (bit flips,
 * truncations, splices), so the fuzz suite also runs under ASan/UBSan with gcc.
 * Usage: fuzz_x [-runs=N] [-seed=S] FILE_OR_DIR... */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

struct input {
	uint8_t *data;
	size_t size;
};

static struct input *inputs;
static size_t n_inputs, cap_inputs;

static void add_file(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return;
	fseek(f, 0, SEEK_END);
	long n = ftell(f);
	rewind(f);
	if (n < 0 || n > (1 << 24)) {
		fclose(f);
		return;
	}
	uint8_t *d = malloc((size_t)n + 1);
	if (!d || fread(d, 1, (size_t)n, f) != (size_t)n) {
		free(d);
		fclose(f);
		return;
	}
	fclose(f);
	if (n_inputs == cap_inputs) {
		cap_inputs = cap_inputs ? 2 * cap_inputs : 16;
		inputs = realloc(inputs, cap_inputs * sizeof(*inputs));
	}
	inputs[n_inputs++] = (struct input){ d, (size_t)n };
}

static void add_path(const char *path)
{
	struct stat st;
	if (stat(path, &st) != 0)
		return;
	if (!S_ISDIR(st.st_mode)) {
		add_file(path);
		return;
	}
	DIR *dir = opendir(path);
	if (!dir)
		return;
	struct dirent *e;
	while ((e = readdir(dir))) {
		if (e->d_name[0] == '.')
			continue;
		char p[4096];
		snprintf(p, sizeof(p), "%s/%s", path, e->d_name);
		add_path(p);
	}
	closedir(dir);
}

static uint64_t rng_state;
static uint64_t rnd(void)
{
	rng_state += 0x9e3779b97f4a7c15ull;
	uint64_t z = rng_state;
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

int main(int argc, char **argv)
{
	long runs = 20000;
	rng_state = 1;
	for (int i = 1; i < argc; i++) {
		if (!strncmp(argv[i], "-runs=", 6))
			runs = atol(argv[i] + 6);
		else if (!strncmp(argv[i], "-seed=", 6))
			rng_state = strtoull(argv[i] + 6, NULL, 0);
		else if (argv[i][0] != '-')
			add_path(argv[i]);
	}
	for (size_t i = 0; i < n_inputs; i++)
		LLVMFuzzerTestOneInput(inputs[i].data, inputs[i].size);
	if (n_inputs == 0) {
		static uint8_t empty[1];
		inputs = calloc(1, sizeof(*inputs));
		inputs[0] = (struct input){ empty, 0 };
		n_inputs = 1;
	}
	size_t max = 0;
	for (size_t i = 0; i < n_inputs; i++)
		if (inputs[i].size > max)
			max = inputs[i].size;
	uint8_t *buf = malloc(2 * max + 64);
	for (long r = 0; r < runs; r++) {
		const struct input *in = &inputs[rnd() % n_inputs];
		size_t n = in->size;
		memcpy(buf, in->data, n);
		int muts = 1 + (int)(rnd() % 8);
		for (int m = 0; m < muts; m++) {
			switch (rnd() % 5) {
			case 0: /* flip a bit */
				if (n)
					buf[rnd() % n] ^= (uint8_t)(1u << (rnd() % 8));
				break;
			case 1: /* random byte */
				if (n)
					buf[rnd() % n] = (uint8_t)rnd();
				break;
			case 2: /* truncate */
				if (n)
					n = rnd() % n;
				break;
			case 3: /* insert bytes */
				if (n + 16 < 2 * max + 64) {
					size_t at = n ? rnd() % n : 0, k = 1 + rnd() % 16;
					memmove(buf + at + k, buf + at, n - at);
					for (size_t j = 0; j < k; j++)
						buf[at + j] = (uint8_t)rnd();
					n += k;
				}
				break;
			case 4: /* interesting values in a 32-bit field */
				if (n >= 4) {
					static const uint32_t vals[] = { 0,	     1,		 0x7fffffff,
									 0x80000000, 0xffffffff, 65535,
									 65536 };
					uint32_t v = vals[rnd() % 7];
					memcpy(buf + rnd() % (n - 3), &v, 4);
				}
				break;
			}
		}
		uint8_t *exact = malloc(n ? n : 1); /* exact size, so ASan sees any over-read */
		memcpy(exact, buf, n);
		LLVMFuzzerTestOneInput(exact, n);
		free(exact);
	}
	printf("fuzz driver: %zu inputs replayed, %ld mutations, no crash\n", n_inputs, runs);
	free(buf);
	return 0;
}
