/* yamldoc.c: build a node tree from libyaml events, keeping positions, and the typed,
 * range-checked getters used by every YAML reader of the project. Aliases share their node; an
 * alias inside the node it names (a cycle) and aliases expanding past MAX_EXPANDED are errors. */
#include "wim/yamldoc.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#define MAX_DEPTH 64
#define MAX_ANCHORS 256
/* nodes the document holds with every alias expanded: aliases share their node, but whoever
 * walks the tree visits it once per alias, so nested aliases ("billion laughs") are bounded */
#define MAX_EXPANDED 1000000

struct wim_ydoc {
	char name[256];
	struct wim_ynode *root;
	/* every node and string is registered here so that free is simple */
	void **allocs;
	size_t n_allocs, cap_allocs;
};

static void *doc_alloc(struct wim_ydoc *d, size_t n)
{
	if (d->n_allocs == d->cap_allocs) {
		size_t nc = d->cap_allocs ? 2 * d->cap_allocs : 64;
		void **na = realloc(d->allocs, nc * sizeof(*na));
		if (!na)
			return NULL;
		d->allocs = na;
		d->cap_allocs = nc;
	}
	void *p = calloc(1, n ? n : 1);
	if (p)
		d->allocs[d->n_allocs++] = p;
	return p;
}

static char *doc_strdup(struct wim_ydoc *d, const char *s, size_t n)
{
	char *p = doc_alloc(d, n + 1);
	if (p)
		memcpy(p, s, n);
	return p;
}

void wim_ydoc_free(struct wim_ydoc *d)
{
	if (!d)
		return;
	for (size_t i = 0; i < d->n_allocs; i++)
		free(d->allocs[i]);
	free(d->allocs);
	free(d);
}

/* growable child lists live outside the arena until the node is complete */
struct building {
	struct wim_ynode *node;
	struct wim_ynode **keys, **items;
	size_t n, cap;
	struct wim_ynode *pending_key; /* maps: key waiting for its value */
	char *anchor; /* its anchor, registered once the collection is complete */
	size_t expanded; /* nodes in it with its aliases expanded, itself included */
};

static int add_child(struct building *b, struct wim_ynode *child)
{
	if (b->node->type == WIM_Y_MAP && !b->pending_key) {
		if (child->type != WIM_Y_SCALAR)
			return -EINVAL;
		b->pending_key = child;
		return 0;
	}
	if (b->n == b->cap) {
		size_t nc = b->cap ? 2 * b->cap : 8;
		struct wim_ynode **ni = realloc(b->items, nc * sizeof(*ni));
		if (!ni)
			return -ENOMEM;
		b->items = ni;
		if (b->node->type == WIM_Y_MAP) {
			struct wim_ynode **nk = realloc(b->keys, nc * sizeof(*nk));
			if (!nk)
				return -ENOMEM;
			b->keys = nk;
		}
		b->cap = nc;
	}
	if (b->node->type == WIM_Y_MAP) {
		b->keys[b->n] = b->pending_key;
		b->pending_key = NULL;
	}
	b->items[b->n++] = child;
	return 0;
}

static int finish(struct wim_ydoc *d, struct building *b)
{
	struct wim_ynode *n = b->node;
	n->n = b->n;
	n->items = doc_alloc(d, b->n * sizeof(*n->items));
	if (!n->items)
		return -ENOMEM;
	if (b->n)
		memcpy(n->items, b->items, b->n * sizeof(*n->items));
	if (n->type == WIM_Y_MAP) {
		n->keys = doc_alloc(d, b->n * sizeof(*n->keys));
		if (!n->keys)
			return -ENOMEM;
		if (b->n)
			memcpy(n->keys, b->keys, b->n * sizeof(*n->keys));
	}
	free(b->items);
	free(b->keys);
	b->items = b->keys = NULL;
	return 0;
}

struct anchor {
	char *name;
	struct wim_ynode *node;
	size_t expanded;
};

static int parse(struct wim_ydoc *d, yaml_parser_t *p, struct wim_diag *diag)
{
	struct building stack[MAX_DEPTH];
	int depth = 0, r = 0;
	struct anchor anchors[MAX_ANCHORS];
	int n_anchors = 0;
	bool done = false;
	memset(stack, 0, sizeof(stack));

	while (!done) {
		yaml_event_t ev;
		if (!yaml_parser_parse(p, &ev)) {
			r = wim_diag_set(diag, -EINVAL, d->name, (int)p->problem_mark.line + 1,
					 (int)p->problem_mark.column + 1, "YAML syntax: %s%s%s",
					 p->problem ? p->problem : "error", p->context ? " " : "",
					 p->context ? p->context : "");
			break;
		}
		int line = (int)ev.start_mark.line + 1, col = (int)ev.start_mark.column + 1;
		struct wim_ynode *node = NULL;
		/* anchor: the name under which node is registered, a scalar's now, a collection's at
		 * its end (so that an alias inside it cannot reach it); open_anchor: the name of the
		 * collection opened here */
		char *anchor = NULL, *open_anchor = NULL;
		size_t expanded = 1;
		switch (ev.type) {
		case YAML_STREAM_END_EVENT:
			done = true;
			break;
		case YAML_DOCUMENT_START_EVENT:
			if (d->root) {
				r = wim_diag_set(diag, -EINVAL, d->name, line, col,
						 "only one YAML document is allowed");
				done = true;
			}
			break;
		case YAML_SCALAR_EVENT:
			node = doc_alloc(d, sizeof(*node));
			if (node) {
				node->type = WIM_Y_SCALAR;
				node->value = doc_strdup(d, (const char *)ev.data.scalar.value,
							 ev.data.scalar.length);
				node->quoted = ev.data.scalar.style == YAML_SINGLE_QUOTED_SCALAR_STYLE ||
					       ev.data.scalar.style == YAML_DOUBLE_QUOTED_SCALAR_STYLE;
				if (!node->value)
					node = NULL;
			}
			if (node && ev.data.scalar.anchor)
				anchor = doc_strdup(d, (const char *)ev.data.scalar.anchor,
						    strlen((const char *)ev.data.scalar.anchor));
			if (!node)
				r = -ENOMEM;
			break;
		case YAML_SEQUENCE_START_EVENT:
		case YAML_MAPPING_START_EVENT:
			if (depth >= MAX_DEPTH) {
				r = wim_diag_set(diag, -EINVAL, d->name, line, col, "nesting deeper than %d",
						 MAX_DEPTH);
				done = true;
				break;
			}
			node = doc_alloc(d, sizeof(*node));
			if (!node) {
				r = -ENOMEM;
				break;
			}
			node->type = ev.type == YAML_SEQUENCE_START_EVENT ? WIM_Y_SEQ : WIM_Y_MAP;
			node->line = line;
			node->column = col;
			const char *a = (const char *)(ev.type == YAML_SEQUENCE_START_EVENT
							       ? ev.data.sequence_start.anchor
							       : ev.data.mapping_start.anchor);
			open_anchor = a ? doc_strdup(d, a, strlen(a)) : NULL;
			break;
		case YAML_ALIAS_EVENT: {
			const char *name = (const char *)ev.data.alias.anchor;
			/* an alias inside the collection it names would make the tree a cycle */
			for (int i = 0; i < depth && !r; i++)
				if (stack[i].anchor && !strcmp(stack[i].anchor, name))
					r = wim_diag_set(diag, -EINVAL, d->name, line, col,
							 "alias *%s inside the node it names (a cycle)",
							 name);
			for (int i = 0; i < n_anchors && !r; i++)
				if (!strcmp(anchors[i].name, name)) {
					node = anchors[i].node;
					expanded = anchors[i].expanded;
				}
			if (!node && !r)
				r = wim_diag_set(diag, -EINVAL, d->name, line, col, "unknown alias *%s",
						 name);
			if (r) {
				node = NULL;
				done = true;
			}
			break;
		}
		case YAML_SEQUENCE_END_EVENT:
		case YAML_MAPPING_END_EVENT: {
			struct building *b = &stack[--depth];
			if ((r = finish(d, b)))
				break;
			node = b->node; /* now complete: attach to the parent below */
			anchor = b->anchor;
			expanded = b->expanded;
			memset(b, 0, sizeof(*b));
			break;
		}
		default:
			break;
		}
		if (node && anchor && n_anchors < MAX_ANCHORS)
			anchors[n_anchors++] = (struct anchor){ anchor, node, expanded };
		bool opened =
			node && (ev.type == YAML_SEQUENCE_START_EVENT || ev.type == YAML_MAPPING_START_EVENT);
		if (node && ev.type == YAML_SCALAR_EVENT) {
			node->line = line;
			node->column = col;
		}
		if (node && !opened) {
			if (depth == 0) {
				d->root = node;
			} else {
				int e = add_child(&stack[depth - 1], node);
				if (e == -EINVAL)
					r = wim_diag_set(diag, -EINVAL, d->name, line, col,
							 "mapping keys must be scalars");
				else if (e)
					r = e;
				stack[depth - 1].expanded += expanded;
				if (!r && stack[depth - 1].expanded > MAX_EXPANDED)
					r = wim_diag_set(diag, -EINVAL, d->name, line, col,
							 "aliases expand the document beyond %d nodes",
							 MAX_EXPANDED);
			}
		}
		if (opened) {
			stack[depth++] =
				(struct building){ .node = node, .anchor = open_anchor, .expanded = 1 };
		}
		yaml_event_delete(&ev);
		if (r)
			break;
	}
	for (int i = 0; i < depth; i++) {
		free(stack[i].items);
		free(stack[i].keys);
	}
	if (!r && !d->root) {
		/* an empty document is an empty mapping */
		d->root = doc_alloc(d, sizeof(*d->root));
		if (!d->root)
			return -ENOMEM;
		d->root->type = WIM_Y_MAP;
		d->root->line = d->root->column = 1;
	}
	if (r == -ENOMEM)
		wim_diag_set(diag, r, d->name, 0, 0, "out of memory");
	return r;
}

static int load(const char *name, FILE *f, const char *text, size_t len, struct wim_ydoc **ret,
		struct wim_diag *diag)
{
	struct wim_ydoc *d = calloc(1, sizeof(*d));
	if (!d)
		return -ENOMEM;
	snprintf(d->name, sizeof(d->name), "%s", name);
	yaml_parser_t p;
	if (!yaml_parser_initialize(&p)) {
		free(d);
		return -ENOMEM;
	}
	if (f)
		yaml_parser_set_input_file(&p, f);
	else
		yaml_parser_set_input_string(&p, (const unsigned char *)text, len);
	int r = parse(d, &p, diag);
	yaml_parser_delete(&p);
	if (r) {
		wim_ydoc_free(d);
		return r;
	}
	*ret = d;
	return 0;
}

int wim_ydoc_load_file(const char *path, struct wim_ydoc **ret, struct wim_diag *diag)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return wim_diag_set(diag, -errno, path, 0, 0, "cannot open: %s", strerror(errno));
	int r = load(path, f, NULL, 0, ret, diag);
	fclose(f);
	return r;
}

int wim_ydoc_load_string(const char *name, const char *text, size_t len, struct wim_ydoc **ret,
			 struct wim_diag *diag)
{
	return load(name, NULL, text, len, ret, diag);
}

const struct wim_ynode *wim_ydoc_root(const struct wim_ydoc *d)
{
	return d->root;
}

const char *wim_ydoc_name(const struct wim_ydoc *d)
{
	return d->name;
}

void wim_yctx_init(struct wim_yctx *c, const struct wim_ydoc *doc, struct wim_diag *diag)
{
	c->doc = doc;
	c->diag = diag;
	c->err = 0;
}

int wim_y_error(struct wim_yctx *c, const struct wim_ynode *at, const char *fmt, ...)
{
	if (c->err)
		return c->err;
	c->err = -EINVAL;
	if (c->diag) {
		char msg[sizeof(c->diag->msg)];
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(msg, sizeof(msg), fmt, ap);
		va_end(ap);
		wim_diag_set(c->diag, c->err, c->doc ? c->doc->name : "", at ? at->line : 0,
			     at ? at->column : 0, "%s", msg);
	}
	return c->err;
}

/* Nodes are owned by the document; `used` is bookkeeping that getters may set on const trees. */
static void mark(const struct wim_ynode *n)
{
	((struct wim_ynode *)n)->used = true;
}

const struct wim_ynode *wim_ymap_lookup(const struct wim_ynode *map, const char *key)
{
	if (!map || map->type != WIM_Y_MAP)
		return NULL;
	for (size_t i = 0; i < map->n; i++)
		if (!strcmp(map->keys[i]->value, key)) {
			mark(map->keys[i]);
			return map->items[i];
		}
	return NULL;
}

const struct wim_ynode *wim_y_node(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				   bool required)
{
	if (c->err)
		return NULL;
	if (!map || map->type != WIM_Y_MAP) {
		wim_y_error(c, map, "expected a mapping");
		return NULL;
	}
	const struct wim_ynode *n = wim_ymap_lookup(map, key);
	if (!n && required)
		wim_y_error(c, map, "missing required key '%s'", key);
	return n;
}

static const struct wim_ynode *typed(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				     bool required, enum wim_ynode_type t, const char *what)
{
	const struct wim_ynode *n = wim_y_node(c, map, key, required);
	if (n && n->type != t) {
		wim_y_error(c, n, "'%s' must be %s", key, what);
		return NULL;
	}
	return n;
}

const struct wim_ynode *wim_y_map(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				  bool required)
{
	return typed(c, map, key, required, WIM_Y_MAP, "a mapping");
}

const struct wim_ynode *wim_y_seq(struct wim_yctx *c, const struct wim_ynode *map, const char *key,
				  bool required)
{
	return typed(c, map, key, required, WIM_Y_SEQ, "a sequence");
}

static bool parse_double(const struct wim_ynode *n, double *ret)
{
	if (n->type != WIM_Y_SCALAR || n->quoted || !n->value[0])
		return false;
	char *end;
	errno = 0;
	double v = strtod(n->value, &end);
	if (errno || *end || !isfinite(v))
		return false;
	*ret = v;
	return true;
}

double wim_y_node_num(struct wim_yctx *c, const struct wim_ynode *n, double min, double max)
{
	double v = 0;
	if (c->err || !n)
		return 0;
	mark(n);
	if (!parse_double(n, &v)) {
		wim_y_error(c, n, "expected a number, got '%s'",
			    n->type == WIM_Y_SCALAR ? n->value : "(not a scalar)");
		return 0;
	}
	if (v < min || v > max) {
		wim_y_error(c, n, "value %g out of range [%g, %g]", v, min, max);
		return 0;
	}
	return v;
}

double wim_y_num(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, double def,
		 double min, double max)
{
	const struct wim_ynode *n = wim_y_node(c, map, key, required);
	if (!n)
		return def;
	double v = 0;
	if (!parse_double(n, &v)) {
		wim_y_error(c, n, "'%s' must be a number, got '%s'", key,
			    n->type == WIM_Y_SCALAR ? n->value : "(not a scalar)");
		return def;
	}
	if (v < min || v > max) {
		wim_y_error(c, n, "'%s' = %g out of range [%g, %g]", key, v, min, max);
		return def;
	}
	mark(n);
	return v;
}

long wim_y_int(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, long def,
	       long min, long max)
{
	const struct wim_ynode *n = wim_y_node(c, map, key, required);
	if (!n)
		return def;
	char *end = NULL;
	long v = 0;
	if (n->type == WIM_Y_SCALAR && !n->quoted && n->value[0]) {
		errno = 0;
		v = strtol(n->value, &end, 0);
	}
	if (!end || *end || errno) {
		wim_y_error(c, n, "'%s' must be an integer, got '%s'", key,
			    n->type == WIM_Y_SCALAR ? n->value : "(not a scalar)");
		return def;
	}
	if (v < min || v > max) {
		wim_y_error(c, n, "'%s' = %ld out of range [%ld, %ld]", key, v, min, max);
		return def;
	}
	mark(n);
	return v;
}

bool wim_y_bool(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, bool def)
{
	const struct wim_ynode *n = wim_y_node(c, map, key, required);
	if (!n)
		return def;
	if (n->type == WIM_Y_SCALAR && !n->quoted) {
		static const char *const t[] = { "true", "yes", "on", "True", "TRUE" };
		static const char *const f[] = { "false", "no", "off", "False", "FALSE" };
		for (size_t i = 0; i < WIM_ARRAY_SIZE(t); i++) {
			if (!strcmp(n->value, t[i])) {
				mark(n);
				return true;
			}
			if (!strcmp(n->value, f[i])) {
				mark(n);
				return false;
			}
		}
	}
	wim_y_error(c, n, "'%s' must be true or false", key);
	return def;
}

const char *wim_y_str(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required,
		      char *buf, size_t len)
{
	const struct wim_ynode *n = wim_y_node(c, map, key, required);
	if (!n)
		return NULL;
	if (n->type != WIM_Y_SCALAR) {
		wim_y_error(c, n, "'%s' must be a string", key);
		return NULL;
	}
	if (strlen(n->value) >= len) {
		wim_y_error(c, n, "'%s' is longer than %zu characters", key, len - 1);
		return NULL;
	}
	mark(n);
	snprintf(buf, len, "%s", n->value);
	return buf;
}

int wim_y_enum(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required, int def,
	       const char *const *words)
{
	const struct wim_ynode *n = wim_y_node(c, map, key, required);
	if (!n)
		return def;
	if (n->type == WIM_Y_SCALAR)
		for (int i = 0; words[i]; i++)
			if (!strcmp(n->value, words[i])) {
				mark(n);
				return i;
			}
	char list[256] = "";
	for (int i = 0; words[i]; i++) {
		size_t l = strlen(list);
		snprintf(list + l, sizeof(list) - l, "%s%s", i ? ", " : "", words[i]);
	}
	wim_y_error(c, n, "'%s' must be one of: %s", key, list);
	return def;
}

int wim_y_num_array(struct wim_yctx *c, const struct wim_ynode *map, const char *key, bool required,
		    double *out, int n_min, int n_max, double min, double max)
{
	const struct wim_ynode *n = wim_y_seq(c, map, key, required);
	if (!n)
		return 0;
	if ((int)n->n < n_min || (int)n->n > n_max) {
		if (n_min == n_max)
			wim_y_error(c, n, "'%s' must have %d elements, has %zu", key, n_min, n->n);
		else
			wim_y_error(c, n, "'%s' must have %d to %d elements, has %zu", key, n_min, n_max,
				    n->n);
		return 0;
	}
	for (size_t i = 0; i < n->n; i++)
		out[i] = wim_y_node_num(c, n->items[i], min, max);
	mark(n);
	return c->err ? 0 : (int)n->n;
}

int wim_y_check_unused(struct wim_yctx *c, const struct wim_ynode *map)
{
	if (c->err || !map || map->type != WIM_Y_MAP)
		return c->err;
	for (size_t i = 0; i < map->n; i++)
		if (!map->keys[i]->used)
			return wim_y_error(c, map->keys[i], "unknown key '%s'", map->keys[i]->value);
	return 0;
}
