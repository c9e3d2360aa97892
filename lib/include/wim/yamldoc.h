/* wim/yamldoc.h: a YAML document tree (libyaml) that remembers where every node was, and
 * typed getters that report file:line:column on the first error. Used by the daemon's
 * configuration, the simulator's parameter and scenario files and the calibration tools. */
#ifndef WIM_YAMLDOC_H
#define WIM_YAMLDOC_H

#include <stdbool.h>
#include <stddef.h>

#include "wim/common.h"

enum wim_ynode_type { WIM_Y_SCALAR = 1, WIM_Y_MAP, WIM_Y_SEQ };

struct wim_ynode {
	enum wim_ynode_type type;
	int line, column; /* 1-based */
	char *value; /* scalars */
	bool quoted; /* scalar was quoted: never a number/bool */
	size_t n; /* map: pairs; seq: items */
	struct wim_ynode **keys;
	struct wim_ynode **items; /* map values or sequence items */
	bool used; /* set by the getters; unknown keys are reported */
};

struct wim_ydoc;

int wim_ydoc_load_file(const char *path, struct wim_ydoc **ret, struct wim_diag *diag);
int wim_ydoc_load_string(const char *name, const char *text, size_t len, struct wim_ydoc **ret,
			 struct wim_diag *diag);
void wim_ydoc_free(struct wim_ydoc *doc);
const struct wim_ynode *wim_ydoc_root(const struct wim_ydoc *doc);
const char *wim_ydoc_name(const struct wim_ydoc *doc);

/* Getter context: the first error sticks in diag/err and later getters become no-ops that
 * return their defaults, so a parser can read a whole section and check once. */
struct wim_yctx {
	const struct wim_ydoc *doc;
	struct wim_diag *diag;
	int err;
};

void wim_yctx_init(struct wim_yctx *c, const struct wim_ydoc *doc, struct wim_diag *diag);
/* Record an error at a node (if none is recorded yet); returns c->err. */
int wim_y_error(struct wim_yctx *c, const struct wim_ynode *at, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

const struct wim_ynode *wim_ymap_lookup(const struct wim_ynode *map, const char *key);
/* Sub-nodes; required=false returns NULL when absent. Wrong node types are errors. */
const struct wim_ynode *wim_y_map(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				  bool required);
const struct wim_ynode *wim_y_seq(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				  bool required);
const struct wim_ynode *wim_y_node(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				   bool required);
/* Scalars with range checks; the default is used when the key is absent and not required. */
double wim_y_num(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, double def,
		 double min, double max);
long wim_y_int(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, long def,
	       long min, long max);
bool wim_y_bool(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, bool def);
/* Copies into buf; error if longer. Returns buf, or NULL when absent and not required. */
const char *wim_y_str(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required,
		      char *buf, size_t len);
/* One of a list of words (NULL-terminated); returns the index, def when absent. */
int wim_y_enum(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, int def,
	       const char *const *words);
/* Value of a scalar node itself. */
double wim_y_node_num(struct wim_yctx *c, const struct wim_ynode *n, double min, double max);
/* Fixed-length numeric array (sequence of n numbers, or n_min..n_max); returns the count. */
int wim_y_num_array(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required,
		    double *out, int n_min, int n_max, double min, double max);
/* Report the first key of map (recursively: false) that no getter has read. */
int wim_y_check_unused(struct wim_yctx *c, const struct wim_ynode *map);

#endif
