/* main.c: wim-sim, the virtual test rig on the command line: simulate traffic, reference
 * runs and hits into captures with ground truth, stream them over UDP like a DAQ, analyse
 * the modes of vehicles and of the joint, compute the spectral dynamic-load floor, convert
 * captures to CSV and back. */
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "tool.h"
#include "wim/yamldoc.h"
#include "wim_build_config.h"

static const char usage_text[] =
	"usage: wim-sim COMMAND [OPTIONS]\n"
	"commands:\n"
	"  traffic   [SCENARIO] -o CAPTURE [-t TRUTH]   mixed traffic into a capture and truth file\n"
	"  reference [SCENARIO] -o CAPTURE [-t TRUTH]   reference runs of named trucks\n"
	"  hits      [SCENARIO] -o CAPTURE [-t TRUTH]   isolated passages and impulses (modal "
	"identification)\n"
	"  stream    [SCENARIO] --to HOST:PORT          the same traffic sent live over UDP\n"
	"  modes     --vehicle NAME|FILE | --joint [FILE]  natural frequencies and dominant DOFs\n"
	"  spectral  --vehicle NAME|FILE [--road-class C] [--speed KMH]  wheel-force PSD and sigma\n"
	"  amplification [--vehicle NAME|FILE] [--speeds LIST]  joint dynamic amplification vs speed\n"
	"  convert   IN OUT                              capture <-> CSV (by extension .csv)\n"
	"run 'wim-sim COMMAND --help' for a command's options\n";

int usage_error(const char *usage, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("wim-sim: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	fputs(usage, stderr);
	return EXIT_USAGE;
}

int diag_error(const struct wim_diag *d)
{
	char buf[1024];
	fprintf(stderr, "wim-sim: %s\n", wim_diag_format(d, buf, sizeof(buf)));
	return 1;
}

static int exists(const char *p)
{
	struct stat st;
	return stat(p, &st) == 0;
}

const char *find_data_file(const char *rel, char *buf, size_t len)
{
	const char *env = getenv("WIM_DATA_DIR");
	if (env) {
		snprintf(buf, len, "%s/%s", env, rel);
		if (exists(buf))
			return buf;
	}
	snprintf(buf, len, "%s/config/%s", WIM_SOURCE_ROOT, rel);
	if (exists(buf))
		return buf;
	snprintf(buf, len, "%s/%s", WIM_DATADIR, rel);
	if (exists(buf))
		return buf;
	return NULL;
}

int load_joint_params(const char *file, struct wim_joint_params *ret)
{
	wim_joint_params_default(ret);
	struct wim_diag d = { 0 };
	if (file) {
		struct wim_ydoc *doc;
		if (wim_ydoc_load_file(file, &doc, &d))
			return diag_error(&d);
		struct wim_yctx c;
		wim_yctx_init(&c, doc, &d);
		int e = wim_joint_params_parse(&c, wim_ydoc_root(doc), ret);
		wim_ydoc_free(doc);
		if (e)
			return diag_error(&d);
	}
	if (wim_joint_params_check(ret, &d))
		return diag_error(&d);
	return 0;
}

const char *resolve_vehicle(const char *arg, char *buf, size_t len)
{
	if (strchr(arg, '/') || strstr(arg, ".yaml")) {
		snprintf(buf, len, "%s", arg);
		return buf;
	}
	char rel[256];
	snprintf(rel, sizeof(rel), "vehicles/%s.yaml", arg);
	return find_data_file(rel, buf, len);
}

int load_vehicle(const char *arg, const char *payload_arg, int loaded, struct wim_veh_params *ret,
		 double *ret_payload)
{
	char buf[1024];
	const char *path = resolve_vehicle(arg, buf, sizeof(buf));
	if (!path) {
		fprintf(stderr, "wim-sim: no vehicle '%s' (not a file, not a shipped type)\n", arg);
		return 1;
	}
	struct wim_diag d = { 0 };
	if (wim_veh_params_load(path, ret, &d))
		return diag_error(&d);
	for (int b = 0; b < WIM_VEH_MAX_BODIES; b++)
		ret_payload[b] = b < ret->n_bodies ? (loaded ? ret->bodies[b].payload_max_kg
							     : ret->bodies[b].payload_min_kg)
						   : 0;
	if (payload_arg) {
		char *s = strdup(payload_arg), *save = NULL;
		int b = 0;
		for (char *tok = strtok_r(s, ",", &save); tok && b < WIM_VEH_MAX_BODIES;
		     tok = strtok_r(NULL, ",", &save))
			ret_payload[b++] = strtod(tok, NULL);
		free(s);
	}
	return 0;
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		fputs(usage_text, stderr);
		return EXIT_USAGE;
	}
	const char *cmd = argv[1];
	if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
		fputs(usage_text, stdout);
		return 0;
	}
	if (!strcmp(cmd, "--version")) {
		printf("wim-sim %s\n", WIM_VERSION);
		return 0;
	}
	if (!strcmp(cmd, "traffic") || !strcmp(cmd, "reference") || !strcmp(cmd, "hits") ||
	    !strcmp(cmd, "stream"))
		return cmd_run(argc - 1, argv + 1);
	if (!strcmp(cmd, "modes"))
		return cmd_modes(argc - 1, argv + 1);
	if (!strcmp(cmd, "spectral"))
		return cmd_spectral(argc - 1, argv + 1);
	if (!strcmp(cmd, "convert"))
		return cmd_convert(argc - 1, argv + 1);
	if (!strcmp(cmd, "amplification"))
		return cmd_amplification(argc - 1, argv + 1);
	fprintf(stderr, "wim-sim: unknown command '%s'\n", cmd);
	fputs(usage_text, stderr);
	return EXIT_USAGE;
}
