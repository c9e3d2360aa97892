/* tool.h: shared pieces of the wim-sim subcommands: usage errors, data-file lookup. */
#ifndef WIM_SIM_TOOL_H
#define WIM_SIM_TOOL_H

#include <stdio.h>

#include "wim/common.h"
#include "wim/sim/joint.h"
#include "wim/sim/vehicle.h"

#define EXIT_USAGE 2

/* Print "wim-sim: message" and the subcommand's usage line to stderr; returns EXIT_USAGE. */
int usage_error(const char *usage, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Print "wim-sim: file:line:column: message"; returns 1. */
int diag_error(const struct wim_diag *d);
/* Find a shipped data file (e.g. "scenarios/traffic.yaml", "vehicles/truck3.yaml"):
 * $WIM_DATA_DIR, then the source tree's config/, then the installed data directory. */
const char *find_data_file(const char *rel, char *buf, size_t len);
/* A vehicle argument: a path to a YAML file, or a name of a shipped vehicle type. */
const char *resolve_vehicle(const char *arg, char *buf, size_t len);
/* Load a vehicle type (name or file) and its payload per body: from "KG,KG,..." if given, else
 * each body's minimum (loaded = 0) or maximum (loaded = 1). Prints the error; returns 0 or 1. */
int load_vehicle(const char *arg, const char *payload_arg, int loaded, struct wim_veh_params *ret,
		 double *ret_payload);

/* Joint parameters: the defaults (wim_joint_params_default), overridden by a joint parameter
 * file if one is given (the keys of config/joints/default.yaml), and checked. Prints the error;
 * returns 0 or 1. */
int load_joint_params(const char *file, struct wim_joint_params *ret);

int cmd_run(int argc, char **argv); /* traffic, reference, hits, stream */
int cmd_modes(int argc, char **argv);
int cmd_spectral(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_amplification(int argc, char **argv);

#endif
